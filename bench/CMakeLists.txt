file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(sources)
  add_executable(smlc_bench ${sources})
  target_link_libraries(smlc_bench PRIVATE smlc_lib smlc_warnings benchmark::benchmark
                        benchmark::benchmark_main)
  target_compile_definitions(smlc_bench PRIVATE SMLC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # `cmake --build build --target bench`: smlc against SciPy and Octave (docs/performance.md).
  # Then how it scales (issue 15): the batched engine per core and on all cores, a 64-run sweep
  # on one process and on 1 and 2 MPI ranks (bench/bench_scale.py).
  add_custom_target(bench
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/compare_peers.py
            --bench $<TARGET_FILE:smlc_bench>
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/bench_scale.py
            --bench $<TARGET_FILE:smlc_bench> --smlc $<TARGET_FILE:smlc_cli>
            "--mpiexec=$<$<BOOL:${SMLC_WITH_MPI}>:${MPIEXEC_EXECUTABLE}>"
    DEPENDS smlc_bench smlc_cli USES_TERMINAL
    COMMENT "Comparing smlc with SciPy and Octave on the same workload")
endif()
