# Google Benchmark executables, one add_executable per file; `ninja benchmarks` builds them all.
# Binaries land in ${CMAKE_BINARY_DIR}/bin (CMAKE_RUNTIME_OUTPUT_DIRECTORY of the top level).
find_package(benchmark REQUIRED)
add_custom_target(benchmarks)

# Segment extraction (paper section 4: scan -> partial map) on generated 361- and 180-ray scans.
add_executable(segment_extraction_bench segment_extraction_bench.cpp)
target_link_libraries(segment_extraction_bench PRIVATE selfloc::sensors benchmark::benchmark)
add_dependencies(benchmarks segment_extraction_bench)
