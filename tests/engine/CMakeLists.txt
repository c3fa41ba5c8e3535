add_executable(engine_tests
  gltf_builder.cpp
  test_file_set.cpp
  test_gltf_loader.cpp
  test_obj_loader.cpp
  test_prepare.cpp
)
target_link_libraries(engine_tests PRIVATE vantage_engine GTest::gtest_main)
include(GoogleTest)
gtest_discover_tests(engine_tests DISCOVERY_TIMEOUT 60)
