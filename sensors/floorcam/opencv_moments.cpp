#include "sensors/floorcam/opencv_moments.h"

#include <opencv2/imgproc.hpp>

namespace selfloc::floorcam {

void momentsOpenCv(const cv::Mat& image8, int window_px, OpenCvMoments& out, OpenCvMomentsWork& w) {
  const cv::Size k(window_px, window_px);
  const int type = CV_32FC(image8.channels());
  image8.convertTo(w.x, type, 1.0, -128.0);
  // Unnormalized box sums with zero borders, divided by the clipped window's pixel count.
  auto box = [&](const cv::Mat& src, cv::Mat& dst) {
    cv::boxFilter(src, dst, -1, k, cv::Point(-1, -1), false, cv::BORDER_CONSTANT);
  };
  if (w.count.size() != image8.size() || w.count.type() != type) {
    const cv::Mat ones(image8.size(), type, cv::Scalar::all(1.0));
    box(ones, w.count);
  }
  box(w.x, w.s1);
  cv::divide(w.s1, w.count, w.s1);  // mean (centred)
  cv::multiply(w.x, w.x, w.p);      // x^2
  box(w.p, w.s2);
  cv::divide(w.s2, w.count, w.s2);
  cv::multiply(w.p, w.x, w.p);  // x^3
  box(w.p, w.s3);
  cv::divide(w.s3, w.count, w.s3);
  cv::multiply(w.p, w.x, w.p);  // x^4
  box(w.p, w.s4);
  cv::divide(w.s4, w.count, w.s4);
  // m4 = E4 - 4 m E3 + 6 m^2 E2 - 3 m^4 = E4 - m (4 E3 - m (6 E2 - 3 m^2))
  cv::Mat& m = w.s1;
  cv::multiply(m, m, w.p);                         // m^2
  cv::addWeighted(w.s2, 6.0, w.p, -3.0, 0.0, w.p);  // 6 E2 - 3 m^2
  cv::multiply(m, w.p, w.p);
  cv::addWeighted(w.s3, 4.0, w.p, -1.0, 0.0, w.p);  // 4 E3 - m (...)
  cv::multiply(m, w.p, w.p);
  cv::subtract(w.s4, w.p, out.moment4);
  cv::add(m, cv::Scalar::all(128.0), out.mean);
}

}  // namespace selfloc::floorcam
