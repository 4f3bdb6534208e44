# One GoogleTest executable per folder; the folder name is its ctest label.
include(GoogleTest)

function(smlc_test_folder folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  if(NOT sources)
    return()
  endif()
  set(target smlc_${folder}_tests)
  add_executable(${target} ${sources})
  target_link_libraries(${target} PRIVATE smlc_lib smlc_warnings GTest::gtest GTest::gtest_main
                        nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus)
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_dependencies(${target} smlc_cli)  # the CLI tests run the built tool
  target_compile_definitions(${target} PRIVATE
    SMLC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SMLC_BINARY_DIR="${PROJECT_BINARY_DIR}"
    SMLC_CLI="$<TARGET_FILE:smlc_cli>")
  # One precompiled header of the third-party and standard headers every test folder includes
  # (built once with the unit tests, reused by the other folders: their flags are the same).
  # Measured on tests/unit/test_scenario_lti.cpp under the sanitizers: 13.6 s of CPU, 7.9 s with
  # it; ~60 test files. Our own headers stay out of it: a change to one rebuilds only its users.
  if(SMLC_TEST_PCH)
    # GCC 12 then reports false -Wstringop-overflow errors on std::string concatenation
    # ("specified bound between 9223372036854775810 and 18446744073709551615", in
    # tests/unit/test_limits.cpp and test_vcm_bode_cli.cpp: the known false positives of GCC < 13
    # in libstdc++'s char_traits): kept a warning in the tests, for that compiler only.
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
      target_compile_options(${target} PRIVATE -Wno-error=stringop-overflow)
    endif()
    if(folder STREQUAL "unit")
      target_precompile_headers(${target} PRIVATE <gtest/gtest.h> <Eigen/Dense>
                                <nlohmann/json.hpp> <algorithm> <cmath> <complex> <filesystem>
                                <functional> <map> <optional> <string> <vector>)
    else()
      target_precompile_headers(${target} REUSE_FROM smlc_unit_tests)
    endif()
  endif()
  gtest_discover_tests(${target} PROPERTIES LABELS ${folder} DISCOVERY_TIMEOUT 60
                       ${ARGN})
endfunction()

option(SMLC_TEST_PCH "Build the test folders with a shared precompiled header" ON)

smlc_test_folder(unit)
option(SMLC_BUILD_ORACLE_TESTS "Build the SciPy/Octave oracle tests" ON)
if(SMLC_BUILD_ORACLE_TESTS)
  smlc_test_folder(oracle PROPERTIES LABELS oracle TIMEOUT 600)
endif()
smlc_test_folder(paper)
smlc_test_folder(faults)
# The IEEJ HDD benchmark (issue 13): plant, tables, baseline and protocol (SciPy oracle inside).
smlc_test_folder(benchmark PROPERTIES TIMEOUT 300)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/realtime/CMakeLists.txt)
  add_subdirectory(realtime)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/compile/CMakeLists.txt)
  add_subdirectory(compile)
endif()

# smlc sweep under mpirun (issue 15): 2 and 4 ranks on loopback give the single process's bytes;
# a failing rank is reported with its runs, the others' rows kept. Label mpi.
if(SMLC_WITH_MPI AND MPIEXEC_EXECUTABLE)
  foreach(np 2 4 fail)
    add_test(NAME mpi_sweep_${np}
             COMMAND /bin/sh ${CMAKE_CURRENT_SOURCE_DIR}/mpi/mpi_sweep.sh $<TARGET_FILE:smlc_cli>
                     ${MPIEXEC_EXECUTABLE}
                     ${PROJECT_SOURCE_DIR}/scenarios/examples/vcm_60hz_pd_vs_smlc.toml ${np})
    set_tests_properties(mpi_sweep_${np} PROPERTIES LABELS mpi TIMEOUT 120)
  endforeach()
endif()

# The shell examples of README.md's usage section and docs/*.md, run against the built tool.
add_test(NAME docs_examples
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs_examples.py ${PROJECT_SOURCE_DIR}
                 $<TARGET_FILE:smlc_cli>)
# Label slow (30 s in the Release build, 86 s under the sanitizers): the Release build runs it;
# the sanitizer build runs the CLI on every scenario file (Cli.EveryScenarioFileValidatesAndRuns).
set_tests_properties(docs_examples PROPERTIES LABELS "docs;slow" TIMEOUT 600)

# The Python module's pytest suite (issue 16): one ctest per python/tests/test_*.py, with the
# module from the build tree, Debian's pytest, and a temporary folder of its own in the build
# tree. Not in the sanitizer build (SMLC_BUILD_PYTHON is off there: see cmake/SmlcPython.cmake).
if(SMLC_BUILD_PYTHON)
  file(GLOB smlc_py_tests CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/python/tests/test_*.py)
  # The fresh-venv install (python/tests/test_install.py) builds the whole library again through
  # setup.py: opt-in (SMLC_TEST_PYTHON_INSTALL=ON), label slow.
  option(SMLC_TEST_PYTHON_INSTALL "Run the fresh-venv pip install test of the Python package" OFF)
  if(NOT SMLC_TEST_PYTHON_INSTALL)
    list(FILTER smlc_py_tests EXCLUDE REGEX "/test_install\\.py$")
  endif()
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/pytest)  # pytest makes --basetemp, not its parent
  foreach(t ${smlc_py_tests})
    get_filename_component(name ${t} NAME_WE)
    add_test(NAME python_${name}
             COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
                     --basetemp=${CMAKE_CURRENT_BINARY_DIR}/pytest/${name} ${t})
    set_tests_properties(python_${name} PROPERTIES LABELS python TIMEOUT 900 ENVIRONMENT
      "PYTHONPATH=${SMLC_PYTHON_DIR};PYTHONDONTWRITEBYTECODE=1;SMLC_CLI=$<TARGET_FILE:smlc_cli>;SMLC_SOURCE_DIR=${PROJECT_SOURCE_DIR};SMLC_BINARY_DIR=${PROJECT_BINARY_DIR}")
  endforeach()
  if(TEST python_test_install)
    set_tests_properties(python_test_install PROPERTIES LABELS "python;slow" RUN_SERIAL TRUE)
  endif()
endif()
