# Issue 7: the 1e9-sample long run as a ctest of its own (labels faults and slow), in Release
# builds only: the sanitizer run excludes it with -LE slow, and the default suite runs a
# shortened version (tests/faults/test_faults.cpp, LongRunShort). It runs `smlc faults --only
# long_run`, which exits 1 when a criterion fails. The fuzz build is its own project (fuzz/).
if(SMLC_BUILD_TESTS AND CMAKE_BUILD_TYPE STREQUAL "Release")
  add_test(NAME faults.long_run_1e9 COMMAND smlc_cli faults --only long_run --no-cli)
  set_tests_properties(faults.long_run_1e9 PROPERTIES LABELS "faults;slow" TIMEOUT 3600)
endif()
