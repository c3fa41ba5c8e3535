add_library(vantage_render STATIC
  src/bsdf.cpp
  src/denoise.cpp
  src/encode.cpp
  src/environment.cpp
  src/heatmap.cpp
  src/image_format.cpp
  src/render_scene.cpp
  src/renderer.cpp
)
add_library(vantage::render ALIAS vantage_render)
target_include_directories(vantage_render PUBLIC include)
target_link_libraries(vantage_render
  PUBLIC vantage_options vantage_engine
  PRIVATE embree TBB::tbb)
# The path tracer never reads errno: without it, std::sqrt is one instruction with no check
# and call for negative arguments (1.7 % fewer instructions in a frame, callgrind).
target_compile_options(vantage_render PRIVATE -fno-math-errno)
