# libFuzzer targets for the scenario parser and the learned-state loader (issue 7), a separate
# CMake build with clang (libFuzzer needs it) and AddressSanitizer + UndefinedBehaviorSanitizer:
#   cmake -S fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_BUILD_TYPE=RelWithDebInfo
#   cmake --build build-fuzz --target fuzz_scenario fuzz_learned_state
# scripts/fuzz.sh does this and runs them (corpus replay, then fixed iterations with a fixed seed).
cmake_minimum_required(VERSION 3.25)
project(smlc_fuzz LANGUAGES CXX)

if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "The fuzz build needs clang (libFuzzer): configure with "
                      "-DCMAKE_CXX_COMPILER=clang++-14 (Debian packages clang-14, libclang-rt-14-dev)")
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
get_filename_component(SMLC_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/.. ABSOLUTE)
list(APPEND CMAKE_MODULE_PATH ${SMLC_ROOT}/cmake)
set(SMLC_BUILD_TESTS OFF)
set(SMLC_BUILD_BENCH OFF)
include(SmlcDependencies)

# The library's sources, instrumented for the fuzzer's coverage and the sanitizers, less what
# the two fuzzers never reach: the batched engine (src/batch: SIMD multiversioning with GCC
# attributes clang refuses), the reproduction, the benchmark protocol, the runners and reports,
# the fault tables other than bad input's checks. Found from the linker's map (-Wl,-Map: 39 of
# the 64 objects are pulled into the two fuzzers); a file left out that a fuzzer needs is a
# link error here, never a silent gap. Compiling only those took the fuzz build from 64 to 39
# translation units (CI's budget).
file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${SMLC_ROOT}/src/*.cpp)
list(FILTER sources EXCLUDE REGEX "/src/(batch|reproduce|benchmark)/")
list(FILTER sources EXCLUDE REGEX
     "/src/faults/(analysis_cases|cases|hostile_input|long_run|output_cases|registry|rig|state_cases)\\.cpp$")
list(FILTER sources EXCLUDE REGEX
     "/src/scenario/(compare|report|run|run_many|sweep)\\.cpp$")
list(FILTER sources EXCLUDE REGEX
     "/src/(analysis/convergence_json|io/peer_state|lti/time_response|plant/two_link_arm)\\.cpp$")
add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                    -fno-omit-frame-pointer -ffp-contract=off)
add_link_options(-fsanitize=address,undefined)
add_library(smlc_fuzz_lib STATIC ${sources})
target_include_directories(smlc_fuzz_lib PUBLIC ${SMLC_ROOT}/include)
target_link_libraries(smlc_fuzz_lib PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
                      tomlplusplus::tomlplusplus Spectra::Spectra PkgConfig::MATIO)
target_compile_definitions(smlc_fuzz_lib PRIVATE SMLC_VERSION="fuzz"
  SMLC_SOURCE_DIR_FOR_DATA="${SMLC_ROOT}" SMLC_INSTALL_DATA_DIR="${SMLC_ROOT}")
find_package(Threads REQUIRED)
target_link_libraries(smlc_fuzz_lib PUBLIC Threads::Threads)

foreach(target scenario learned_state)
  add_executable(fuzz_${target} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE smlc_fuzz_lib)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
