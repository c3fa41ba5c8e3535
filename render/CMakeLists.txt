# The path tracer arrives with its own issue; the target exists so the layering is in place.
add_library(vantage_render INTERFACE)
add_library(vantage::render ALIAS vantage_render)
target_include_directories(vantage_render INTERFACE include)
target_link_libraries(vantage_render INTERFACE vantage_engine)
