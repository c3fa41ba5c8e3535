add_executable(render_tests
  test_render.cpp
  ${PROJECT_SOURCE_DIR}/tests/engine/mesh_builders.cpp
)
target_include_directories(render_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/engine)
target_link_libraries(render_tests PRIVATE vantage_render vantage_engine OpenImageIO::OpenImageIO TBB::tbb GTest::gtest_main)
target_compile_definitions(render_tests PRIVATE VANTAGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
include(GoogleTest)
gtest_discover_tests(render_tests DISCOVERY_TIMEOUT 60)
