# selfloc::engine: sensor-independent geometry, candidates, scoring, matching, pose graphs.
# Eigen + oneTBB; Ceres (pose_graph_covariance.cpp only, PRIVATE).
add_library(selfloc_engine
  corner.cpp
  free_space.cpp
  likelihood_field.cpp
  candidates.cpp
  evaluation.cpp
  matcher.cpp
  point_refinement.cpp
  point_map.cpp
  pose_graph.cpp
  pose_graph_covariance.cpp
  refinement.cpp
  segment_map.cpp
  vote_grid.cpp
  occupancy_grid.cpp
  vectorize.cpp
  voting_localizer.cpp
  localization/pose_ekf.cpp
)
add_library(selfloc::engine ALIAS selfloc_engine)
target_include_directories(selfloc_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(selfloc_engine PUBLIC Eigen3::Eigen TBB::tbb PRIVATE Ceres::ceres)
