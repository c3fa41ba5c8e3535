add_library(vantage_engine STATIC
  src/embree_scene.cpp
  src/error.cpp
  src/extremity.cpp
  src/file_set.cpp
  src/gltf_accessor.cpp
  src/gltf_draco.cpp
  src/geodesic.cpp
  src/gltf_meshopt.cpp
  src/gltf_loader.cpp
  src/image_decode.cpp
  src/load.cpp
  src/math.cpp
  src/mesh.cpp
  src/obj_loader.cpp
  src/polygon.cpp
  src/prepare.cpp
  src/roi.cpp
  src/scene.cpp
  src/simplify.cpp
  src/spin_image.cpp
  src/surface_map.cpp
  src/symmetry.cpp
  src/views.cpp
)
add_library(vantage::engine ALIAS vantage_engine)
target_include_directories(vantage_engine PUBLIC include)
# TinyGLTF precedes anything that could pull in Draco's private copy of tinygltf.
target_link_libraries(vantage_engine
  PUBLIC vantage_options
  PRIVATE TinyGLTF::TinyGLTF tinyobjloader::tinyobjloader meshoptimizer::meshoptimizer nlohmann_json::nlohmann_json
          OpenImageIO::OpenImageIO TBB::tbb draco::draco Eigen3::Eigen Spectra::Spectra Qhull::qhull_r embree)
