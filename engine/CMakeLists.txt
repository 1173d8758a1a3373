# selfloc::engine: sensor-independent geometry, candidates, scoring, matching. Eigen + oneTBB only.
add_library(selfloc_engine
  corner.cpp
  free_space.cpp
  candidates.cpp
  evaluation.cpp
  matcher.cpp
  point_refinement.cpp
  refinement.cpp
  vote_grid.cpp
)
add_library(selfloc::engine ALIAS selfloc_engine)
target_include_directories(selfloc_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(selfloc_engine PUBLIC Eigen3::Eigen TBB::tbb)
