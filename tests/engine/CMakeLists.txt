add_executable(engine_tests
  gltf_builder.cpp
  test_file_set.cpp
  test_gltf_loader.cpp
  test_obj_loader.cpp
  test_prepare.cpp
  test_shared_models.cpp
)
target_link_libraries(engine_tests PRIVATE vantage_engine GTest::gtest_main)
include(GoogleTest)
gtest_discover_tests(engine_tests DISCOVERY_TIMEOUT 60)
target_compile_definitions(engine_tests PRIVATE VANTAGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
