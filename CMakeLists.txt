cmake_minimum_required(VERSION 3.22)
project(selfloc VERSION 0.1.0 LANGUAGES C CXX)  # C: FindMPI (pulled in by PCL -> VTK) needs it

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(SELFLOC_SANITIZE "Build with -fsanitize=address,undefined" OFF)
option(SELFLOC_UNIT_TESTS_ONLY "Build only the layers and their unit tests (the sanitizer pass)" OFF)
option(SELFLOC_WITH_PCL "Build the PCL ICP peer (sensors/laser/pcl_icp.cpp)" ON)
option(SELFLOC_WITH_PYTHON "Build the Python module (bindings/python, pybind11)" ON)
# The layers are static libraries that the Python module links into a shared object.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

add_compile_options(-Wall -Wextra)
# GCC 12 reports -Wrestrict false positives inside std::string's operator+ (GCC bug 105329).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-restrict)
endif()
if(SELFLOC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Ceres REQUIRED)
find_package(Threads REQUIRED)
# The libraries the front ends, the formats and the commands use (all Debian packages, scripts/setup.sh).
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(CycloneDDS REQUIRED)  # robot/coop: the robots of `selfloc coop robot` talk over DDS
# gRPC + protobuf for the live service (robot/service): Debian 12 ships gRPCConfig.cmake; elsewhere
# pkg-config's grpc++ is the fallback.
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG QUIET)
if(TARGET gRPC::grpc++)
  set(SELFLOC_GRPCPP gRPC::grpc++)
else()
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(GRPCPP REQUIRED IMPORTED_TARGET grpc++)
  set(SELFLOC_GRPCPP PkgConfig::GRPCPP)
endif()
set(SELFLOC_PROTOBUF protobuf::libprotobuf)

add_subdirectory(engine)
add_subdirectory(sensors)
add_subdirectory(robot)

include(CTest)
if(SELFLOC_WITH_PYTHON AND NOT SELFLOC_UNIT_TESTS_ONLY)
  add_subdirectory(bindings/python)
endif()
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(NOT SELFLOC_UNIT_TESTS_ONLY)
  add_subdirectory(bench)
endif()
