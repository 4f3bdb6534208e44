# The kernel compiles as float and with -fno-exceptions -fno-rtti (firmware builds), and the
# result runs (label compile). Kernel headers only: no smlc_lib, no gtest.
add_executable(smlc_compile_kernel_noexcept ${CMAKE_CURRENT_SOURCE_DIR}/kernel_noexcept.cpp)
target_link_libraries(smlc_compile_kernel_noexcept PRIVATE smlc_kernel smlc_warnings)
target_compile_options(smlc_compile_kernel_noexcept PRIVATE -fno-exceptions -fno-rtti)
add_test(NAME compile_kernel_float_noexcept_nortti COMMAND smlc_compile_kernel_noexcept)
set_tests_properties(compile_kernel_float_noexcept_nortti PROPERTIES LABELS compile)
