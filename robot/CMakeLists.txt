# selfloc::robot: protocols, reports and the `selfloc` command. May include sensors/ and engine/.
# cli/ (the `selfloc` command and its argument parsing), io/ (file formats), protocols/ (P1-P3 and the
# CARMEN adapter of batch integration).
add_library(selfloc_robot
  cli/cli_args.cpp
  cli/progress.cpp
  config/configuration.cpp
  io/atomic_file.cpp
  io/format.cpp
  io/json_writer.cpp
  io/map_io.cpp
  io/segment_map_io.cpp
  io/svg.cpp
  io/trajectory.cpp
  protocols/integrate_log.cpp
  protocols/integration_outputs.cpp
  protocols/pairs_protocol.cpp
  protocols/relocalize_protocol.cpp
  exploration/coverage.cpp
  exploration/frontiers.cpp
  exploration/explorer.cpp
  exploration/plan_picture.cpp
  exploration/generated_map.cpp
  cli/plan_command.cpp
  cli/bench_moments_command.cpp
  cli/floorcam_command.cpp
  cli/floorcam_analysis_command.cpp
  cli/omni_command.cpp
  cli/omni_localize_command.cpp
)
add_library(selfloc::robot ALIAS selfloc_robot)

target_link_libraries(selfloc_robot PUBLIC selfloc::sensors
  PRIVATE ZLIB::ZLIB yaml-cpp opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json)
target_include_directories(selfloc_robot SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  coop/hall_scenario.cpp
  coop/coop_plot.cpp
  coop/dds_robot.cpp
  cli/coop_command.cpp
# Cooperative localization over DDS (robot/coop/): the message type from IDL (idlc), the shipped Cyclone
# configuration compiled in as a string, OpenCV for the pictures, CLI11 and nlohmann-json for `coop`.
idlc_generate(TARGET selfloc_coop_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/coop/coop_messages.idl)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/coop/cyclonedds.xml SELFLOC_COOP_DDS_XML)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/coop_dds_config.inc "R\"xml(${SELFLOC_COOP_DDS_XML})xml\"\n")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/coop/cyclonedds.xml)
target_include_directories(selfloc_robot PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(selfloc_robot PUBLIC CycloneDDS::ddsc opencv_core opencv_imgproc opencv_imgcodecs
                      CLI11::CLI11 nlohmann_json::nlohmann_json PRIVATE selfloc_coop_idl)
  cli/omni_command.cpp
# cli/omni_command: images, JSON, arguments.
target_link_libraries(selfloc_robot PUBLIC opencv_imgcodecs CLI11::CLI11 PRIVATE nlohmann_json::nlohmann_json fmt::fmt)
if(TARGET selfloc_pcl_icp)
  target_link_libraries(selfloc_robot PUBLIC selfloc::pcl_icp)
  target_compile_definitions(selfloc_robot PUBLIC SELFLOC_HAVE_PCL_ICP=1)
endif()

add_subdirectory(service)

if(NOT SELFLOC_UNIT_TESTS_ONLY)
  add_executable(selfloc cli/selfloc_main.cpp)
  target_link_libraries(selfloc PRIVATE selfloc::robot)
  add_executable(selfloc selfloc_main.cpp)
  target_link_libraries(selfloc PRIVATE selfloc::robot selfloc::service)
endif()
