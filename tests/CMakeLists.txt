include(GoogleTest)

# Where the tests find the project's own data and the shared real logs (absent: dataset tests skip and
# say why). SELFLOC_DATASETS can be overridden: cmake -DSELFLOC_DATASETS=/path/to/logs.
set(SELFLOC_DATASETS "${PROJECT_SOURCE_DIR}/../shared/datasets" CACHE PATH "Radish CARMEN logs")

function(selfloc_test_executable name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    SELFLOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SELFLOC_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
    SELFLOC_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
    SELFLOC_DATASETS_DIR="${SELFLOC_DATASETS}"
    SELFLOC_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${T_LABELS}")
endfunction()

file(GLOB ENGINE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/engine/*_test.cpp)
file(GLOB SENSORS_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sensors/*_test.cpp)
file(GLOB ROBOT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/robot/*_test.cpp)
file(GLOB DATASET_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/datasets/*_test.cpp)

if(ENGINE_TESTS)
  selfloc_test_executable(engine_tests SOURCES ${ENGINE_TESTS} LIBS selfloc::engine LABELS unit)
endif()
if(SENSORS_TESTS)
  selfloc_test_executable(sensors_tests SOURCES ${SENSORS_TESTS} LIBS selfloc::sensors LABELS unit)
endif()
if(ROBOT_TESTS)
  selfloc_test_executable(robot_tests SOURCES ${ROBOT_TESTS} LIBS selfloc::robot selfloc::service LABELS unit)
  # cli_test.cpp runs bin/selfloc: build it with the tests (absent in SELFLOC_UNIT_TESTS_ONLY builds,
  # where those tests skip).
  if(TARGET selfloc)
    add_dependencies(robot_tests selfloc)
  endif()
endif()

# Real-data tests run the protocols on ../shared/datasets: Release only, not in the sanitizer pass.
if(NOT SELFLOC_UNIT_TESTS_ONLY AND DATASET_TESTS)
  selfloc_test_executable(dataset_tests SOURCES ${DATASET_TESTS} LIBS selfloc::robot selfloc::service LABELS dataset)
endif()
