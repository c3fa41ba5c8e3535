add_executable(engine_tests
  format_writers.cpp
  gltf_builder.cpp
  test_file_set.cpp
  test_formats.cpp
  test_formats_shared.cpp
  test_gltf_compression.cpp
  test_gltf_loader.cpp
  test_image_codec.cpp
  test_obj_loader.cpp
  test_point_clouds.cpp
  mesh_builders.cpp
  test_prepare.cpp
  test_weld.cpp
  test_roi.cpp
  test_shared_models.cpp
  test_views.cpp
)
# Draco's and meshoptimizer's encoders write the compressed test inputs; libpng and libjpeg the
# image variants that engine/image's own encoders do not write.
# TinyGLTF must precede draco on the link line (LinkOrder test; DEPENDENCIES.md trap 3).
target_link_libraries(engine_tests PRIVATE vantage_engine TinyGLTF::TinyGLTF meshoptimizer::meshoptimizer draco::draco TBB::tbb ZLIB::ZLIB PNG::PNG JPEG::JPEG nlohmann_json::nlohmann_json GTest::gtest_main ${CMAKE_DL_LIBS})
include(GoogleTest)
gtest_discover_tests(engine_tests DISCOVERY_TIMEOUT 60)
target_compile_definitions(engine_tests PRIVATE VANTAGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
