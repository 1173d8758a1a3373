# selfloc::sensors: raw sensor data -> engine inputs. May include engine/, never robot/.
# laser/ (scans, CARMEN logs, segments: paper section 4), floorcam/ (section 2), omni/ (section 3),
# sim/ (the worlds the project renders itself for tests and demos).
add_library(selfloc_sensors
  laser/scan.cpp
  laser/carmen_log.cpp
  laser/segment_extraction.cpp
  laser/odometry.cpp
  floorcam/calibration.cpp
  floorcam/calibration_io.cpp
  floorcam/calibrate_images.cpp
  floorcam/dynamic_threshold.cpp
  floorcam/floor_analysis.cpp
  floorcam/floor_mapping.cpp
  floorcam/free_floor_polygon.cpp
  floorcam/homography_estimation.cpp
  floorcam/hsl.cpp
  floorcam/image_io.cpp
  floorcam/opencv_moments.cpp
  floorcam/square_detection.cpp
  omni/mirror_model.cpp
  omni/panorama.cpp
  omni/radial_edges.cpp
  omni/edge_scoring.cpp
  omni/edge_tracker.cpp
  omni/triangulation.cpp
  omni/omni_localizer.cpp
  omni/relocalization.cpp
  omni/drive_dir.cpp
  sim/floor_plan.cpp
  sim/laser_sim.cpp
  sim/floorcam_render.cpp
  sim/omni_plan.cpp
  sim/omni_render.cpp
  sim/omni_drive.cpp
)
add_library(selfloc::sensors ALIAS selfloc_sensors)
# The cameras' images are OpenCV matrices in their headers; yaml-cpp reads CALIB.yaml and MIRROR.yaml.
target_link_libraries(selfloc_sensors PUBLIC selfloc::engine opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d
                      PRIVATE ZLIB::ZLIB yaml-cpp fmt::fmt)
target_include_directories(selfloc_sensors SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})

# PCL is slow to compile: it is confined to this one translation unit and its own target.
if(SELFLOC_WITH_PCL AND NOT SELFLOC_UNIT_TESTS_ONLY)
  # Debian 12: PCLConfig loads VTK, whose targets name MPI::MPI_C without finding MPI themselves.
  find_package(MPI COMPONENTS C QUIET)
  find_package(PCL 1.10 REQUIRED COMPONENTS common registration kdtree search)
  add_library(selfloc_pcl_icp laser/pcl_icp.cpp)
  add_library(selfloc::pcl_icp ALIAS selfloc_pcl_icp)
  target_link_libraries(selfloc_pcl_icp PUBLIC selfloc::sensors)
  target_include_directories(selfloc_pcl_icp SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(selfloc_pcl_icp PRIVATE ${PCL_DEFINITIONS})
  target_link_libraries(selfloc_pcl_icp PRIVATE ${PCL_LIBRARIES})
  # GCC 12 reports -Warray-bounds inside Eigen's SSE code as inlined from PCL's registration headers
  # (third-party code, not ours); keep the rest of the warnings on.
  target_compile_options(selfloc_pcl_icp PRIVATE -Wno-array-bounds)
endif()
