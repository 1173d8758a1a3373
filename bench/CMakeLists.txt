# Google Benchmark executables, one add_executable per file; `ninja benchmarks` builds them all.
# Binaries land in ${CMAKE_BINARY_DIR}/bin (CMAKE_RUNTIME_OUTPUT_DIRECTORY of the top level).
find_package(benchmark REQUIRED)
add_custom_target(benchmarks)

# The shared Radish logs (also set, with the same default, by tests/CMakeLists.txt).
set(SELFLOC_DATASETS "${PROJECT_SOURCE_DIR}/../shared/datasets" CACHE PATH "Radish CARMEN logs")

# Segment extraction (paper section 4: scan -> partial map) on generated 361- and 180-ray scans, and on
# the intel log's scans when the dataset is there.
add_executable(segment_extraction_bench segment_extraction_bench.cpp)
target_link_libraries(segment_extraction_bench PRIVATE selfloc::sensors benchmark::benchmark)
target_compile_definitions(segment_extraction_bench PRIVATE SELFLOC_DATASETS_DIR="${SELFLOC_DATASETS}")
add_dependencies(benchmarks segment_extraction_bench)

# Protocol P4 for the transformation-evaluation kernel: Matcher::evaluate at 1, 2, ... threads on the
# candidate lists of protocol P1's pairs of a real log (SELFLOC_LOG, default the intel log), speed-up
# against 1 thread and identical results against evaluateSerial; and Matcher::match per pair.
add_executable(evaluation_bench evaluation_bench.cpp)
target_link_libraries(evaluation_bench PRIVATE selfloc::robot benchmark::benchmark)
target_compile_definitions(evaluation_bench PRIVATE SELFLOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(benchmarks evaluation_bench)

# The spatial index of the transformation measure: the engine's grid (SegmentIndex) against a FLANN
# kd-tree over points sampled along M1's segments and against brute force, per pair (index build +
# every candidate) on evaluation_bench's workload, one thread; checks the three measures are identical.
# FLANN is used header-only and only here (the engine does not depend on it); its headers need lz4.
find_package(PkgConfig)
if(PkgConfig_FOUND)
  pkg_check_modules(SELFLOC_LZ4 IMPORTED_TARGET liblz4)
endif()
find_path(SELFLOC_FLANN_INCLUDE_DIR flann/flann.hpp)
if(SELFLOC_FLANN_INCLUDE_DIR AND TARGET PkgConfig::SELFLOC_LZ4)
  add_executable(segment_index_bench segment_index_bench.cpp)
  target_include_directories(segment_index_bench SYSTEM PRIVATE ${SELFLOC_FLANN_INCLUDE_DIR})
  target_link_libraries(segment_index_bench PRIVATE selfloc::robot benchmark::benchmark PkgConfig::SELFLOC_LZ4)
  target_compile_definitions(segment_index_bench PRIVATE SELFLOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(benchmarks segment_index_bench)
else()
  message(STATUS "segment_index_bench not built: FLANN headers (libflann-dev) or liblz4 not found")
endif()

# Protocol P4 for the voting localizer (paper section 2.4): the hypothesis Gaussian summation and a whole
# localize() at 1, 2, ... threads on protocol P2's queries of a real log (SELFLOC_LOG, default intel),
# speed-up against 1 thread and identical surfaces and poses at every thread count.
add_executable(localizer_bench localizer_bench.cpp)
target_link_libraries(localizer_bench PRIVATE selfloc::robot benchmark::benchmark)
target_compile_definitions(localizer_bench PRIVATE SELFLOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(benchmarks localizer_bench)
