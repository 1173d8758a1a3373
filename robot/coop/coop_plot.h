#pragma once
// Pictures of cooperative localization (OpenCV): the hall with the robots' tracks and their uncertainty
// ellipses, and the scaling plot of the distributed and centralized update times.
#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "engine/geometry/segment.h"

namespace selfloc::coop {

using Bgr = std::array<unsigned char, 3>;

struct PlotTrack {
  std::vector<Vec2> points;  // metres, map frame
  Bgr color{0, 0, 0};
  int thickness = 1;
};
struct PlotEllipse {
  Vec2 center = Vec2::Zero();
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Identity();  // of the position, m^2; drawn at 2 sigma
  Bgr color{0, 0, 0};
};

// PNG bytes of the hall (walls grey, landmarks as black crosses) with the tracks and ellipses, y up.
std::string hallPng(const std::vector<Segment>& walls, const std::vector<Vec2>& landmarks,
                    const std::vector<PlotTrack>& tracks, const std::vector<PlotEllipse>& ellipses,
                    double px_per_m = 40.0);

// PNG bytes of a log-log plot of series against n (one colour each, named in a legend).
struct PlotSeries {
  std::string name;
  std::vector<double> y;
  Bgr color{0, 0, 0};
};
std::string logLogPng(const std::string& title, const std::string& y_label, const std::vector<double>& n,
                      const std::vector<PlotSeries>& series);

}  // namespace selfloc::coop
