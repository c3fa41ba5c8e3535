add_executable(render_tests
  test_render.cpp
  test_render_formats.cpp
  test_render_points.cpp
  ${PROJECT_SOURCE_DIR}/tests/engine/format_writers.cpp
  ${PROJECT_SOURCE_DIR}/tests/engine/mesh_builders.cpp
)
# render/src for render_math.hpp: its sampling helpers have known answers of their own.
target_include_directories(render_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/engine ${PROJECT_SOURCE_DIR}/render/src)
target_link_libraries(render_tests PRIVATE vantage_render vantage_engine TBB::tbb ZLIB::ZLIB GTest::gtest_main)
target_compile_definitions(render_tests PRIVATE VANTAGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
include(GoogleTest)
gtest_discover_tests(render_tests DISCOVERY_TIMEOUT 60)
