# libFuzzer harnesses (SELFLOC_FUZZ=ON, clang): build/fuzz/fuzz_NAME, seeded from corpus/NAME/ and run
# for a bounded time by scripts/fuzz.sh. tests/robot/fuzz_corpus_test.cpp feeds the same corpus (and
# the crashes found, kept in corpus/NAME/ too) to the same bodies in every build.
foreach(name carmen map_server segment_map tum configuration floorcam_files image omni_files service_frame)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE selfloc::robot selfloc::service)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endforeach()
