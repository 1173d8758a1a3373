#include "sensors/laser/pcl_icp.h"

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/icp.h>
#include <pcl/registration/transformation_estimation_2D.h>

#include <cmath>

namespace selfloc::laser {

namespace {
pcl::PointCloud<pcl::PointXYZ>::Ptr toCloud(const std::vector<Vec2>& points) {
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->reserve(points.size());
  for (const Vec2& p : points)
    cloud->push_back(pcl::PointXYZ(static_cast<float>(p.x()), static_cast<float>(p.y()), 0.0f));
  return cloud;
}
}  // namespace

PclIcpResult pclIcpAlign(const std::vector<Vec2>& points1, const std::vector<Vec2>& points2,
                         const Pose2& initial, const PclIcpOptions& options) {
  PclIcpResult result{initial, false, 0.0};
  if (points1.size() < 3 || points2.size() < 3) return result;
  pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
  icp.setTransformationEstimation(
      pcl::make_shared<pcl::registration::TransformationEstimation2D<pcl::PointXYZ, pcl::PointXYZ>>());
  icp.setInputSource(toCloud(points2));
  icp.setInputTarget(toCloud(points1));
  icp.setMaxCorrespondenceDistance(options.max_correspondence_distance);
  icp.setMaximumIterations(options.max_iterations);
  icp.setTransformationEpsilon(options.transformation_epsilon);
  icp.setEuclideanFitnessEpsilon(options.euclidean_fitness_epsilon);
  Eigen::Matrix4f guess = Eigen::Matrix4f::Identity();
  const float c = static_cast<float>(std::cos(initial.theta)), s = static_cast<float>(std::sin(initial.theta));
  guess(0, 0) = c, guess(0, 1) = -s, guess(1, 0) = s, guess(1, 1) = c;
  guess(0, 3) = static_cast<float>(initial.x), guess(1, 3) = static_cast<float>(initial.y);
  pcl::PointCloud<pcl::PointXYZ> aligned;
  icp.align(aligned, guess);
  const Eigen::Matrix4f T = icp.getFinalTransformation();
  result.T_1_2 = Pose2(T(0, 3), T(1, 3), std::atan2(T(1, 0), T(0, 0)));
  result.converged = icp.hasConverged();
  result.fitness = icp.getFitnessScore();
  return result;
}

}  // namespace selfloc::laser
