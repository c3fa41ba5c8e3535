add_library(vantage_api STATIC
  src/error_response.cpp
  src/options.cpp
  src/result.cpp
  src/upload.cpp
)
add_library(vantage::api ALIAS vantage_api)
target_include_directories(vantage_api PUBLIC include)
target_link_libraries(vantage_api
  PUBLIC vantage_options vantage_engine vantage_render
  PRIVATE nlohmann_json::nlohmann_json OpenSSL::Crypto)
