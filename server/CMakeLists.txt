# The service and the command line, one static library per folder so that the build checks who
# may use whom:
#
#   ops/   configuration (file, VANTAGE_* variables, flags), metrics, log lines
#   jobs/  the pipeline a job runs (load → prepare → roi → views → render → encode), the job
#          queue interface with its in-memory and Redis backends, the job store, the result and
#          texture caches
#   http/  the HTTP service: routes, request handling, auth, the OpenAPI document, the web page
#          (ui/: its HTML, CSS and JavaScript, compiled in) (uses jobs, ops)
#   cli/   the `vantage` executable: one file per subcommand, main.cpp only dispatching (uses all)
#
# Below them: api/ (options, uploads, result JSON), render/, engine/.

add_library(vantage_ops STATIC ops/config.cpp ops/metrics.cpp)
target_include_directories(vantage_ops PUBLIC ops)
target_link_libraries(vantage_ops PUBLIC vantage_options vantage_engine PRIVATE nlohmann_json::nlohmann_json spdlog::spdlog)

add_library(vantage_jobs STATIC
  jobs/job_queue.cpp
  jobs/job_store.cpp
  jobs/pipeline.cpp
  jobs/redis_jobs.cpp
  jobs/texture_cache.cpp
)
target_include_directories(vantage_jobs PUBLIC jobs)
target_link_libraries(vantage_jobs
  PUBLIC vantage_options vantage_engine vantage_render vantage_api
  PRIVATE nlohmann_json::nlohmann_json PkgConfig::HIREDIS spdlog::spdlog)

# api/openapi.json compiled in; regenerated when the file changes.
file(READ ${PROJECT_SOURCE_DIR}/api/openapi.json OPENAPI_DOCUMENT)
configure_file(http/openapi_document.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/openapi_document.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/api/openapi.json)

# The web page (GET /, server/http/ui/) compiled in the same way, one raw string per file.
set(UI_FILES index.html:UI_INDEX_HTML ui.css:UI_CSS ui.js:UI_JS icon.svg:UI_ICON_SVG)
foreach(entry ${UI_FILES})
  string(REPLACE ":" ";" pair ${entry})
  list(GET pair 0 ui_file)
  list(GET pair 1 ui_variable)
  file(READ ${CMAKE_CURRENT_SOURCE_DIR}/http/ui/${ui_file} ${ui_variable})
  string(FIND "${${ui_variable}}" ")vantage_ui\"" delimiter_at)
  if(NOT delimiter_at EQUAL -1)
    message(FATAL_ERROR "server/http/ui/${ui_file} holds the raw string's delimiter )vantage_ui\"")
  endif()
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/http/ui/${ui_file})
endforeach()
configure_file(http/ui_resources.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/ui_resources.cpp @ONLY)

add_library(vantage_http STATIC http/guarded_server.cpp http/http_service.cpp http/ui_page.cpp
                                ${CMAKE_CURRENT_BINARY_DIR}/openapi_document.cpp ${CMAKE_CURRENT_BINARY_DIR}/ui_resources.cpp)
target_include_directories(vantage_http PUBLIC http)
target_link_libraries(vantage_http
  PUBLIC vantage_options vantage_ops vantage_jobs vantage_api
  PRIVATE nlohmann_json::nlohmann_json PkgConfig::HTTPLIB OpenSSL::Crypto spdlog::spdlog)

# The sanitizer and fuzz builds stop here: they need the HTTP layer, not the command line.
if(VANTAGE_ENGINE_ONLY OR VANTAGE_FUZZ)
  return()
endif()

add_library(vantage_cli STATIC
  cli/config_command.cpp
  cli/directory_file_set.cpp
  cli/gallery_command.cpp
  cli/inspect_command.cpp
  cli/model_files.cpp
  cli/render_command.cpp
  cli/roi_command.cpp
  cli/serve_command.cpp
  cli/thumbnail_command.cpp
  cli/views_command.cpp
)
target_include_directories(vantage_cli PUBLIC cli)
target_link_libraries(vantage_cli
  PUBLIC vantage_options vantage_http vantage_jobs vantage_ops
  PRIVATE nlohmann_json::nlohmann_json CLI11::CLI11 spdlog::spdlog)

# What the server tests link: everything above the API.
add_library(vantage_server INTERFACE)
target_link_libraries(vantage_server INTERFACE vantage_http vantage_jobs vantage_ops vantage_cli)

add_executable(vantage cli/main.cpp)
target_link_libraries(vantage PRIVATE vantage_cli vantage_api CLI11::CLI11)
# The executable lands at build/vantage, as the README says.
set_target_properties(vantage PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
