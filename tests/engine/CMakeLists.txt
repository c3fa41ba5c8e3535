add_executable(engine_tests
  test_file_set.cpp
)
target_link_libraries(engine_tests PRIVATE vantage_engine GTest::gtest_main)
include(GoogleTest)
gtest_discover_tests(engine_tests DISCOVERY_TIMEOUT 60)
