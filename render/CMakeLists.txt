add_library(vantage_render STATIC
  src/bsdf.cpp
  src/denoise.cpp
  src/encode.cpp
  src/environment.cpp
  src/heatmap.cpp
  src/render_scene.cpp
  src/renderer.cpp
)
add_library(vantage::render ALIAS vantage_render)
target_include_directories(vantage_render PUBLIC include)
target_link_libraries(vantage_render
  PUBLIC vantage_options vantage_engine
  PRIVATE embree TBB::tbb OpenImageIO::OpenImageIO)
