file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(sources)
  add_executable(smlc_bench ${sources})
  target_link_libraries(smlc_bench PRIVATE smlc_lib smlc_warnings benchmark::benchmark
                        benchmark::benchmark_main)
  target_compile_definitions(smlc_bench PRIVATE SMLC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
