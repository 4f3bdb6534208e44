# Real-time properties of the kernel (label realtime): noexcept, zero allocations in step().
# Its own executable: it interposes malloc (or, in the sanitizer build, installs the sanitizer's
# allocation hooks), which must not leak into the other test executables. Kernel only.
add_executable(smlc_realtime_tests ${CMAKE_CURRENT_SOURCE_DIR}/test_realtime.cpp)
target_link_libraries(smlc_realtime_tests PRIVATE smlc_kernel smlc_warnings GTest::gtest
                      GTest::gtest_main)
gtest_discover_tests(smlc_realtime_tests PROPERTIES LABELS realtime DISCOVERY_TIMEOUT 60)
