# selfloc::engine: sensor-independent geometry, grids, matching, localization, mapping. The folders
# follow the paper: geometry/ (poses, segments, partial maps, free space), grid/ (section 2.3: vote
# grid, occupancy, vectorization), points/ (returns: point map and its Gauss-Newton), matching/
# (section 4: corners, candidates, evaluation, refinement, the matcher), localization/ (section 2.4),
# mapping/ (segment map, pose graph, batch integration and loop closure).
# Eigen + oneTBB; Ceres (pose_graph_covariance.cpp only, PRIVATE).
add_library(selfloc_engine
  geometry/free_space.cpp
  grid/cell_limit.cpp
  grid/likelihood_field.cpp
  grid/occupancy_grid.cpp
  grid/vectorize.cpp
  grid/vote_grid.cpp
  points/point_map.cpp
  points/point_refinement.cpp
  matching/candidates.cpp
  matching/corner.cpp
  matching/evaluation.cpp
  matching/matcher.cpp
  matching/refinement.cpp
  localization/voting_localizer.cpp
  mapping/integrator.cpp
  mapping/loop_closure.cpp
  mapping/pose_graph.cpp
  mapping/pose_graph_covariance.cpp
  mapping/segment_map.cpp
  planning/planning_options.cpp
  planning/obstacle_polygons.cpp
  planning/grown_obstacles.cpp
  planning/piece_index.cpp
  planning/visibility_planner.cpp
  planning/grid_planner.cpp
  planning/planning_map.cpp
  cooperative/measurements.cpp
  cooperative/centralized_filter.cpp
  cooperative/distributed_filter.cpp
  vision/moment_image.cpp
  vision/floor_projection.cpp
  vision/floor_calibration_error.cpp
  localization/pose_ekf.cpp
)
add_library(selfloc::engine ALIAS selfloc_engine)
target_include_directories(selfloc_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(selfloc_engine PUBLIC Eigen3::Eigen TBB::tbb PRIVATE Ceres::ceres)
