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

# The library, instrumented for the fuzzer's coverage and the sanitizers; nothing else of it.
set(SMLC_BUILD_TESTS OFF CACHE BOOL "" FORCE)
set(SMLC_BUILD_BENCH OFF CACHE BOOL "" FORCE)
set(SMLC_BUILD_EXAMPLES OFF CACHE BOOL "" FORCE)
# clang warns about other things than GCC: the GCC builds keep -Werror, this one reports only.
set(SMLC_WERROR OFF CACHE BOOL "" FORCE)
add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                    -fno-omit-frame-pointer)
add_link_options(-fsanitize=address,undefined)
add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/.. smlc EXCLUDE_FROM_ALL)

foreach(target scenario learned_state)
  add_executable(fuzz_${target} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE smlc_lib)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
