# selfloc::robot: protocols, reports and the `selfloc` command. May include sensors/ and engine/.
add_library(selfloc_robot
  atomic_file.cpp
  cli_args.cpp
  format.cpp
  json_writer.cpp
  svg.cpp
  map_io.cpp
  integration.cpp
  loop_closure.cpp
  integration_outputs.cpp
  odometry.cpp
  pairs_protocol.cpp
  segment_map_io.cpp
  progress.cpp
  relocalize_protocol.cpp
  trajectory.cpp
  cli/omni_command.cpp
)
add_library(selfloc::robot ALIAS selfloc_robot)
target_link_libraries(selfloc_robot PUBLIC selfloc::sensors PRIVATE ZLIB::ZLIB)
# cli/omni_command: images, JSON, arguments.
target_link_libraries(selfloc_robot PUBLIC opencv_imgcodecs CLI11::CLI11 nlohmann_json::nlohmann_json PRIVATE fmt::fmt)
if(TARGET selfloc_pcl_icp)
  target_link_libraries(selfloc_robot PUBLIC selfloc::pcl_icp)
  target_compile_definitions(selfloc_robot PUBLIC SELFLOC_HAVE_PCL_ICP=1)
endif()

if(NOT SELFLOC_UNIT_TESTS_ONLY)
  add_executable(selfloc selfloc_main.cpp)
  target_link_libraries(selfloc PRIVATE selfloc::robot)
endif()
