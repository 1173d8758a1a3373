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
  coop/hall_scenario.cpp
  coop/coop_plot.cpp
  coop/dds_robot.cpp
  cli/coop_command.cpp
)
add_library(selfloc::robot ALIAS selfloc_robot)
target_link_libraries(selfloc_robot PUBLIC selfloc::sensors PRIVATE ZLIB::ZLIB)

# Cooperative localization over DDS (robot/coop/): the message type from IDL (idlc), the shipped Cyclone
# configuration compiled in as a string, OpenCV for the pictures, CLI11 and nlohmann-json for `coop`.
idlc_generate(TARGET selfloc_coop_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/coop/coop_messages.idl)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/coop/cyclonedds.xml SELFLOC_COOP_DDS_XML)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/coop_dds_config.inc "R\"xml(${SELFLOC_COOP_DDS_XML})xml\"\n")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/coop/cyclonedds.xml)
target_include_directories(selfloc_robot PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(selfloc_robot PUBLIC CycloneDDS::ddsc opencv_core opencv_imgproc opencv_imgcodecs
                      CLI11::CLI11 nlohmann_json::nlohmann_json PRIVATE selfloc_coop_idl)
if(TARGET selfloc_pcl_icp)
  target_link_libraries(selfloc_robot PUBLIC selfloc::pcl_icp)
  target_compile_definitions(selfloc_robot PUBLIC SELFLOC_HAVE_PCL_ICP=1)
endif()

if(NOT SELFLOC_UNIT_TESTS_ONLY)
  add_executable(selfloc selfloc_main.cpp)
  target_link_libraries(selfloc PRIVATE selfloc::robot)
endif()
