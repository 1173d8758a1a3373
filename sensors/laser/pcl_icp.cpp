#include "sensors/laser/pcl_icp.h"

#include <pcl/console/print.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/icp.h>
#include <pcl/registration/transformation_estimation_2D.h>

#include <cmath>
#include <mutex>

namespace selfloc::laser {

namespace {
pcl::PointCloud<pcl::PointXYZ>::Ptr toCloud(const std::vector<Vec2>& points, double max_range) {
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->reserve(points.size());
  for (const Vec2& p : points)
    if (max_range <= 0.0 || p.squaredNorm() <= max_range * max_range)
      cloud->push_back(pcl::PointXYZ(static_cast<float>(p.x()), static_cast<float>(p.y()), 0.0f));
  return cloud;
}

// nr_iterations_ is protected in PCL 1.13 (no getter).
class Icp2D : public pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> {
 public:
  int iterations() const { return nr_iterations_; }
};

Eigen::Matrix4f toMatrix(const Pose2& T) {
  Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
  const float c = static_cast<float>(std::cos(T.theta)), s = static_cast<float>(std::sin(T.theta));
  m(0, 0) = c, m(0, 1) = -s, m(1, 0) = s, m(1, 1) = c;
  m(0, 3) = static_cast<float>(T.x), m(1, 3) = static_cast<float>(T.y);
  return m;
}
}  // namespace

PclIcpResult pclIcpAlign(const std::vector<Vec2>& points1, const std::vector<Vec2>& points2,
                         const Pose2& initial, const PclIcpOptions& options) {
  // PCL prints "Not enough correspondences found" to stderr for every pair that drifts out of its
  // gate: the pair just scores as not converged, so keep the benchmark's output readable.
  static std::once_flag quiet;
  std::call_once(quiet, [] { pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS); });

  PclIcpResult result{initial, false, 0.0, 0};
  const auto target = toCloud(points1, options.max_range);
  const auto source = toCloud(points2, options.max_range);
  if (target->size() < 3 || source->size() < 3 || options.stages.empty()) return result;

  // Nearest neighbours come from PCL's default KdTreeFLANN. Its per-query knnSearch opens an OpenMP
  // parallel region (one thread), which costs a futex system call in libgomp and most of the time per
  // pair. It is the stock PCL a user gets, so it stays in the timings.
  Icp2D icp;
  icp.setTransformationEstimation(
      pcl::make_shared<pcl::registration::TransformationEstimation2D<pcl::PointXYZ, pcl::PointXYZ>>());
  icp.setInputSource(source);
  icp.setInputTarget(target);
  icp.setTransformationEpsilon(options.transformation_epsilon);
  // PCL wants the cosine; a threshold <= 0 would make it fall back to 1 - transformation_epsilon.
  icp.setTransformationRotationEpsilon(1.0 - options.rotation_epsilon);
  icp.setEuclideanFitnessEpsilon(options.euclidean_fitness_epsilon);
  icp.setUseReciprocalCorrespondences(options.reciprocal_correspondences);
  Eigen::Matrix4f guess = toMatrix(initial);
  pcl::PointCloud<pcl::PointXYZ> aligned;
  for (const PclIcpStage& stage : options.stages) {
    icp.setMaxCorrespondenceDistance(stage.max_correspondence_distance);
    icp.setMaximumIterations(stage.max_iterations);
    icp.align(aligned, guess);
    guess = icp.getFinalTransformation();
    result.iterations += icp.iterations();
  }
  result.T_1_2 = Pose2(guess(0, 3), guess(1, 3), std::atan2(guess(1, 0), guess(0, 0)));
  result.converged = icp.hasConverged();
  result.fitness = icp.getFitnessScore();
  return result;
}

}  // namespace selfloc::laser
