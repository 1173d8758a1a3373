# selfloc::engine: sensor-independent geometry, candidates, scoring, matching, pose graphs.
# Eigen + oneTBB; Ceres (pose_graph.cpp only, PRIVATE).
add_library(selfloc_engine
  corner.cpp
  free_space.cpp
  candidates.cpp
  evaluation.cpp
  matcher.cpp
  point_refinement.cpp
  pose_graph.cpp
  refinement.cpp
  vote_grid.cpp
)
add_library(selfloc::engine ALIAS selfloc_engine)
target_include_directories(selfloc_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(selfloc_engine PUBLIC Eigen3::Eigen TBB::tbb PRIVATE Ceres::ceres)
