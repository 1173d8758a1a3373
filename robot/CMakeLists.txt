# selfloc::robot: protocols, reports and the `selfloc` command. May include sensors/ and engine/.
# cli/ (the `selfloc` command and its argument parsing), io/ (file formats), protocols/ (P1-P3 and the
# CARMEN adapter of batch integration).
add_library(selfloc_robot
  cli/cli_args.cpp
  cli/progress.cpp
  cli/bench_command.cpp
  cli/bench_limits.cpp
  cli/bench_moments_command.cpp
  cli/bench_scaling.cpp
  cli/coop_command.cpp
  cli/floorcam_command.cpp
  cli/floorcam_analysis_command.cpp
  cli/omni_command.cpp
  cli/omni_localize_command.cpp
  cli/plan_command.cpp
  config/configuration.cpp
  coop/hall_scenario.cpp
  coop/coop_plot.cpp
  coop/dds_robot.cpp
  exploration/coverage.cpp
  exploration/frontiers.cpp
  exploration/explorer.cpp
  exploration/plan_picture.cpp
  exploration/generated_map.cpp
  io/atomic_file.cpp
  io/report_json.cpp
  io/line_reader.cpp
  io/machine_info.cpp
  io/map_io.cpp
  io/segment_map_io.cpp
  io/svg.cpp
  io/trajectory.cpp
  protocols/integrate_log.cpp
  protocols/integration_outputs.cpp
  protocols/pairs_protocol.cpp
  protocols/relations.cpp
  protocols/relocalize_protocol.cpp
)
add_library(selfloc::robot ALIAS selfloc_robot)
target_link_libraries(selfloc_robot PUBLIC selfloc::sensors CLI11::CLI11 nlohmann_json::nlohmann_json
                      PRIVATE yaml-cpp fmt::fmt)

# Cooperative localization over DDS (robot/coop/): the message type from IDL (idlc), the shipped Cyclone
# configuration compiled in as a string.
idlc_generate(TARGET selfloc_coop_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/coop/coop_messages.idl)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/coop/cyclonedds.xml SELFLOC_COOP_DDS_XML)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/coop_dds_config.inc "R\"xml(${SELFLOC_COOP_DDS_XML})xml\"\n")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/coop/cyclonedds.xml)
target_include_directories(selfloc_robot PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(selfloc_robot PUBLIC CycloneDDS::ddsc PRIVATE selfloc_coop_idl)

if(TARGET selfloc_pcl_icp)
  target_link_libraries(selfloc_robot PUBLIC selfloc::pcl_icp)
  target_compile_definitions(selfloc_robot PUBLIC SELFLOC_HAVE_PCL_ICP=1)
endif()

add_subdirectory(service)

if(NOT SELFLOC_UNIT_TESTS_ONLY)
  add_executable(selfloc cli/selfloc_main.cpp)
  target_link_libraries(selfloc PRIVATE selfloc::robot selfloc::service)
endif()
