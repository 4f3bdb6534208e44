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
  gtest_discover_tests(${target} PROPERTIES LABELS ${folder} DISCOVERY_TIMEOUT 60
                       ${ARGN})
endfunction()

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
set_tests_properties(docs_examples PROPERTIES LABELS docs TIMEOUT 600)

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
