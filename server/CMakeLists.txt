
# api/openapi.json compiled in; regenerated when the file changes.
file(READ ${PROJECT_SOURCE_DIR}/api/openapi.json OPENAPI_DOCUMENT)
configure_file(src/openapi_document.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/openapi_document.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/api/openapi.json)

add_library(vantage_server STATIC
  src/config.cpp
  src/directory_file_set.cpp
  src/gallery_command.cpp
  src/http_service.cpp
  src/inspect_command.cpp
  src/job_queue.cpp
  src/job_store.cpp
  src/metrics.cpp
  src/pipeline.cpp
  src/redis_jobs.cpp
  src/result_cache.cpp
  src/roi_command.cpp
  src/views_command.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/openapi_document.cpp
)
target_include_directories(vantage_server PUBLIC src)
target_link_libraries(vantage_server
  PUBLIC vantage_options vantage_engine vantage_render vantage_api
  PRIVATE nlohmann_json::nlohmann_json PkgConfig::HTTPLIB PkgConfig::HIREDIS OpenSSL::Crypto spdlog::spdlog)

add_executable(vantage src/main.cpp)
target_link_libraries(vantage PRIVATE vantage_server CLI11::CLI11 spdlog::spdlog)
# The executable lands at build/vantage, as the README says.
set_target_properties(vantage PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
