# The Python module `selfloc` (pybind11), built into build/python/ so that
#   PYTHONPATH=build/python python3 -c 'import selfloc'
# works from the repository root. Its tests (tests/test_selfloc.py, unittest) run under ctest.
# Debian's python3-numpy, python3-dev and pybind11-dev belong to /usr/bin/python3: prefer it over
# another interpreter earlier on PATH (pyenv, a virtualenv without numpy).
if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development REQUIRED)
find_package(pybind11 CONFIG REQUIRED)
pybind11_add_module(selfloc_python selfloc_module.cpp)
set_target_properties(selfloc_python PROPERTIES OUTPUT_NAME selfloc
                                                LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(selfloc_python PRIVATE selfloc::robot)

if(BUILD_TESTING)
  add_test(NAME python_bindings
           COMMAND ${Python3_EXECUTABLE} -m unittest discover -v -s ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_bindings PROPERTIES
    LABELS python
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;SELFLOC_DATA_DIR=${PROJECT_SOURCE_DIR}/data"
    TIMEOUT 600)
endif()
