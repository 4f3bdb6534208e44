file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(sources)
  add_executable(smlc_bench ${sources})
  target_link_libraries(smlc_bench PRIVATE smlc_lib smlc_warnings benchmark::benchmark
                        benchmark::benchmark_main)
  target_compile_definitions(smlc_bench PRIVATE SMLC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # `cmake --build build --target bench`: smlc against SciPy and Octave (docs/performance.md).
  add_custom_target(bench
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/compare_peers.py
            --bench $<TARGET_FILE:smlc_bench>
    DEPENDS smlc_bench USES_TERMINAL
    COMMENT "Comparing smlc with SciPy and Octave on the same workload")
endif()
