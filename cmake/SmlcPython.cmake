# The `smlc` Python module (issue 16): pybind11 over smlc_lib, built into
# ${CMAKE_BINARY_DIR}/python/smlc/ next to copies of python/smlc/*.py, so that
# `PYTHONPATH=build/python /usr/bin/python3 -c "import smlc"` works from the build tree.
# Always Debian's /usr/bin/python3 (its numpy, SciPy, pytest), unless Python_EXECUTABLE is given.
include_guard(GLOBAL)

if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the smlc module")
endif()
set(PYBIND11_FINDPYTHON ON)
# Under ASan+UBSan a Python extension needs the sanitizer runtime preloaded into the interpreter
# (LD_PRELOAD=libasan.so, and leak reports from Python itself): the sanitizer build skips it.
set(_smlc_python_default OFF)
if(NOT SMLC_SANITIZE)
  find_package(Python 3.9 COMPONENTS Interpreter Development.Module QUIET)
  if(Python_FOUND)
    find_package(pybind11 2.6 CONFIG QUIET)
    if(pybind11_FOUND)
      set(_smlc_python_default ON)
    endif()
  endif()
endif()
option(SMLC_BUILD_PYTHON "Build the smlc Python module (pybind11; on where it is found)"
       ${_smlc_python_default})
if(NOT SMLC_BUILD_PYTHON)
  if(SMLC_SANITIZE)
    message(STATUS "smlc: Python module off (sanitizer build)")
  else()
    message(STATUS "smlc: Python module off (pybind11-dev or python3-dev not found, or "
                   "SMLC_BUILD_PYTHON=OFF)")
  endif()
  return()
endif()
if(SMLC_SANITIZE)
  message(FATAL_ERROR "smlc: SMLC_BUILD_PYTHON=ON with SMLC_SANITIZE=ON is not supported "
                      "(the interpreter would need the sanitizer runtime preloaded)")
endif()
find_package(Python 3.9 COMPONENTS Interpreter Development.Module REQUIRED)
find_package(pybind11 2.6 CONFIG REQUIRED)

# The extension links the static library: its code must be position independent. With
# -fno-semantic-interposition GCC keeps inlining the library's own functions as without -fPIC.
set_target_properties(smlc_lib PROPERTIES POSITION_INDEPENDENT_CODE ON)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(smlc_lib PRIVATE -fno-semantic-interposition)
endif()

set(SMLC_PYTHON_DIR ${CMAKE_BINARY_DIR}/python)
file(GLOB SMLC_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/src/*.cpp)
pybind11_add_module(smlc_python MODULE ${SMLC_PYTHON_SOURCES})
set_target_properties(smlc_python PROPERTIES OUTPUT_NAME _smlc
                      LIBRARY_OUTPUT_DIRECTORY ${SMLC_PYTHON_DIR}/smlc)
target_link_libraries(smlc_python PRIVATE smlc_lib smlc_warnings nlohmann_json::nlohmann_json)
target_compile_definitions(smlc_python PRIVATE SMLC_VERSION="${PROJECT_VERSION}")

# The pure-Python part of the package, copied next to the extension at every build.
file(GLOB SMLC_PYTHON_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/smlc/*.py)
set(_smlc_python_copies)
foreach(f ${SMLC_PYTHON_FILES})
  get_filename_component(name ${f} NAME)
  add_custom_command(OUTPUT ${SMLC_PYTHON_DIR}/smlc/${name}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${f} ${SMLC_PYTHON_DIR}/smlc/${name}
                     DEPENDS ${f} VERBATIM)
  list(APPEND _smlc_python_copies ${SMLC_PYTHON_DIR}/smlc/${name})
endforeach()
add_custom_target(smlc_python_files ALL DEPENDS ${_smlc_python_copies})
add_dependencies(smlc_python smlc_python_files)

# scikit-build-core (where it is available; not in Debian 12) builds this same project and
# installs what `cmake --install` puts under its wheel's root: the package folder.
if(DEFINED SKBUILD)
  install(TARGETS smlc_python LIBRARY DESTINATION smlc)
  install(FILES ${SMLC_PYTHON_FILES} DESTINATION smlc)
endif()
