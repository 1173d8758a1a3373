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
