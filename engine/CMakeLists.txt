# The engine: from uploaded files to the chosen viewpoints, one static library per stage so that
# the dependency direction is checked by the build (a stage sees only the headers of the stages
# it links):
#
#   core  ← mesh ← load          (load knows nothing of roi or views)
#      ↖ image ↙ ↖ roi ← views
#
#   core/   error codes, vector math, the scene model the loaders produce, large buffers
#   image/  image files in memory: PNG and JPEG with libpng and libjpeg-turbo, everything else
#           through OpenImageIO in libvantage_oiio.so, a module opened only when needed
#   mesh/   the welded mesh, prepare (instances → one world mesh), simplification, polygon
#           triangulation, the Embree scene of a mesh
#   load/   file sets, limits, every format's reader (glTF, OBJ, STL, PLY, OFF, 3MF), texture decoding
#   roi/    spin images, diffusion distance, geodesics, extremities, the surface map, computeRoi
#   views/  symmetry planes, visibility, the greedy selection
#
# vantage_engine is all of them, for render/, api/, server/ and the tests.

function(vantage_engine_stage name)
  cmake_parse_arguments(STAGE "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(vantage_${name} STATIC ${STAGE_SOURCES})
  target_include_directories(vantage_${name} PUBLIC ${name}/include PRIVATE ${name}/src)
  target_link_libraries(vantage_${name} PUBLIC vantage_options ${STAGE_PUBLIC_DEPS} PRIVATE ${STAGE_PRIVATE_DEPS})
endfunction()

vantage_engine_stage(core
  SOURCES core/src/error.cpp core/src/math.cpp core/src/scene.cpp)

vantage_engine_stage(mesh
  SOURCES mesh/src/embree_scene.cpp mesh/src/mesh.cpp mesh/src/polygon.cpp mesh/src/prepare.cpp
          mesh/src/point_spacing.cpp mesh/src/simplify.cpp
  PUBLIC_DEPS vantage_core embree
  PRIVATE_DEPS meshoptimizer::meshoptimizer)

vantage_engine_stage(image
  SOURCES image/src/image_codec.cpp image/src/jpeg_codec.cpp image/src/oiio_module.cpp image/src/png_codec.cpp
  PUBLIC_DEPS vantage_core
  PRIVATE_DEPS PNG::PNG JPEG::JPEG ${CMAKE_DL_LIBS})
# The module is found in the build tree too (the tests and benches live in its subfolders).
set_source_files_properties(image/src/oiio_module.cpp PROPERTIES
  COMPILE_DEFINITIONS VANTAGE_OIIO_BUILD_DIR="${CMAKE_BINARY_DIR}")

# OpenImageIO, with its ~250 shared libraries, only in a module that is dlopen'ed when an image
# needs it (image/src/oiio_abi.h): build/libvantage_oiio.so, next to build/vantage.
add_library(vantage_oiio MODULE image/oiio/vantage_oiio.cpp)
target_include_directories(vantage_oiio PRIVATE image/src)
target_link_libraries(vantage_oiio PRIVATE vantage_options OpenImageIO::OpenImageIO)
set_target_properties(vantage_oiio PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}
                                              CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
# Whatever links the image stage gets the module built too.
add_dependencies(vantage_image vantage_oiio)

# TinyGLTF precedes anything that could pull in Draco's private copy of tinygltf.
vantage_engine_stage(load
  SOURCES load/src/file_set.cpp load/src/gltf_accessor.cpp load/src/gltf_draco.cpp
          load/src/gltf_loader.cpp load/src/gltf_meshopt.cpp load/src/image_decode.cpp
          load/src/load.cpp load/src/obj_loader.cpp load/src/off_loader.cpp load/src/ply_loader.cpp
          load/src/polygon_soup.cpp load/src/stl_loader.cpp load/src/threemf_components.cpp load/src/threemf_loader.cpp
          load/src/libzip_source_fix.cpp load/src/zip_bound.cpp
  PUBLIC_DEPS vantage_core vantage_mesh
  PRIVATE_DEPS vantage_image TinyGLTF::TinyGLTF tinyobjloader::tinyobjloader meshoptimizer::meshoptimizer
               nlohmann_json::nlohmann_json TBB::tbb draco::draco
               PkgConfig::LIB3MF ZLIB::ZLIB)

vantage_engine_stage(roi
  SOURCES roi/src/appearance.cpp roi/src/extremity.cpp roi/src/geodesic.cpp roi/src/roi.cpp roi/src/spin_image.cpp
          roi/src/surface_map.cpp
  PUBLIC_DEPS vantage_mesh
  PRIVATE_DEPS TBB::tbb Eigen3::Eigen Spectra::Spectra Qhull::qhull_r)

vantage_engine_stage(views
  SOURCES views/src/symmetry.cpp views/src/upright.cpp views/src/views.cpp
  PUBLIC_DEPS vantage_roi
  PRIVATE_DEPS TBB::tbb Eigen3::Eigen)

add_library(vantage_engine INTERFACE)
target_link_libraries(vantage_engine INTERFACE vantage_load vantage_views vantage_image)
add_library(vantage::engine ALIAS vantage_engine)
