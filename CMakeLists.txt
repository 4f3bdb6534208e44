cmake_minimum_required(VERSION 3.25)
project(smlc VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Sliding-mode based learning control for repetitive disturbances in servo systems")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SMLC_WERROR "Treat warnings as errors" ON)
option(SMLC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SMLC_NATIVE "Tune for the build machine (-march=native); the result may not run elsewhere" OFF)
option(SMLC_BUILD_TESTS "Build the tests" ON)
option(SMLC_BUILD_BENCH "Build the benchmarks" ON)
option(SMLC_BUILD_EXAMPLES "Build the examples" ON)
# SMLC_BUILD_PYTHON (the `smlc` Python module, issue 16) is declared in cmake/SmlcPython.cmake:
# ON where pybind11 is found, OFF in the sanitizer build.

include(GNUInstallDirs)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(SmlcDependencies)

# Flags for our own code only (dependencies' headers are included as SYSTEM by their targets).
add_library(smlc_warnings INTERFACE)
target_compile_options(smlc_warnings INTERFACE -Wall -Wextra -Wpedantic -ffp-contract=off
                       $<$<BOOL:${SMLC_WERROR}>:-Werror> $<$<BOOL:${SMLC_NATIVE}>:-march=native>)
# GCC 12 reports false -Wrestrict errors inside libstdc++'s std::string (GCC bug 105329) and false
# -Warray-bounds errors on loops bounded by a run-time count it cannot relate to the array size
# (GCC bug 105762) at -O2/-O3: keep those two as warnings, for that compiler only.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(smlc_warnings INTERFACE -Wno-error=restrict -Wno-error=array-bounds)
  # With -march=native on an AVX-512 machine, GCC 12 reports -Wmaybe-uninitialized inside its own
  # avx512fintrin.h (`__Y = __Y`) wherever Eigen's AVX-512 reductions are inlined: hundreds of
  # false reports that made SMLC_NATIVE=ON fail under -Werror. Off for native builds only.
  if(SMLC_NATIVE)
    target_compile_options(smlc_warnings INTERFACE -Wno-maybe-uninitialized)
  endif()
endif()
if(SMLC_SANITIZE)
  target_compile_options(smlc_warnings INTERFACE -fsanitize=address,undefined
                         -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(smlc_warnings INTERFACE -fsanitize=address,undefined)
  target_compile_definitions(smlc_warnings INTERFACE SMLC_SANITIZE=1)
endif()

# Put the tool at the top of the build tree: build/smlc.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# --- The real-time kernel: header only, the standard library and Eigen headers, nothing else.
add_library(smlc_kernel INTERFACE)
add_library(smlc::kernel ALIAS smlc_kernel)
target_include_directories(smlc_kernel INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(smlc_kernel INTERFACE Eigen3::Eigen)
target_compile_features(smlc_kernel INTERFACE cxx_std_20)

# --- The main library: every src/<layer>/*.cpp.
file(GLOB_RECURSE SMLC_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(smlc_lib ${SMLC_SOURCES})
add_library(smlc::smlc ALIAS smlc_lib)
set_target_properties(smlc_lib PROPERTIES OUTPUT_NAME smlc EXPORT_NAME smlc)
target_link_libraries(smlc_lib PUBLIC smlc_kernel Eigen3::Eigen
                      PRIVATE $<BUILD_INTERFACE:smlc_warnings> nlohmann_json::nlohmann_json
                              tomlplusplus::tomlplusplus Spectra::Spectra PkgConfig::MATIO)
target_compile_definitions(smlc_lib PRIVATE SMLC_VERSION="${PROJECT_VERSION}"
  SMLC_SOURCE_DIR_FOR_DATA="${CMAKE_CURRENT_SOURCE_DIR}"
  SMLC_INSTALL_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/smlc")
find_package(Threads REQUIRED)
target_link_libraries(smlc_lib PUBLIC Threads::Threads)

# --- The command-line tool.
file(GLOB SMLC_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/apps/smlc/*.cpp)
add_executable(smlc_cli ${SMLC_APP_SOURCES})
set_target_properties(smlc_cli PROPERTIES OUTPUT_NAME smlc)
target_link_libraries(smlc_cli PRIVATE smlc_lib smlc_warnings CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(smlc_cli PRIVATE SMLC_VERSION="${PROJECT_VERSION}"
                           SMLC_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
# Sweeps across machines (issue 15): `mpirun -np K smlc sweep ...` splits the grid over the ranks.
# On where Open MPI (Debian's libopenmpi-dev) is found; only the command-line tool links it.
# Off by default under the sanitizers (Open MPI's own allocations read as leaks there).
# (The CXX component: the project enables no C compiler; the MPI-2 C++ bindings are not used.)
set(MPI_CXX_SKIP_MPICXX ON)
find_package(MPI COMPONENTS CXX QUIET)
set(smlc_mpi_default ${MPI_CXX_FOUND})
if(SMLC_SANITIZE)
  set(smlc_mpi_default OFF)
endif()
option(SMLC_WITH_MPI "Build smlc sweep's MPI split (mpirun -np K smlc sweep)" ${smlc_mpi_default})
if(SMLC_WITH_MPI)
  if(NOT MPI_CXX_FOUND)
    message(FATAL_ERROR "SMLC_WITH_MPI=ON but no MPI was found (apt-get install libopenmpi-dev)")
  endif()
  target_link_libraries(smlc_cli PRIVATE MPI::MPI_CXX)
  target_compile_definitions(smlc_cli PRIVATE SMLC_WITH_MPI=1)
endif()

include(SmlcPython)  # issue 16: before tests/, which runs the module's pytest suite

if(SMLC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SMLC_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(SMLC_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()

include(SmlcFaults)  # issue 7: the long-run test (label slow)

# --- Install: headers, libraries, tool, package config (find_package(smlc)).
install(DIRECTORY include/smlc DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS smlc_kernel smlc_lib EXPORT smlcTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS smlc_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY scenarios/ DESTINATION ${CMAKE_INSTALL_DATADIR}/smlc/scenarios)
install(DIRECTORY scripts/ DESTINATION ${CMAKE_INSTALL_DATADIR}/smlc/scripts FILES_MATCHING PATTERN "*.py")
install(EXPORT smlcTargets NAMESPACE smlc:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/smlc)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/smlcConfig.cmake.in ${CMAKE_BINARY_DIR}/smlcConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/smlc)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/smlcConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/smlcConfig.cmake ${CMAKE_BINARY_DIR}/smlcConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/smlc)
