add_library(vantage_server STATIC
  src/directory_file_set.cpp
  src/inspect_command.cpp
  src/roi_command.cpp
  src/views_command.cpp
)
target_include_directories(vantage_server PUBLIC src)
target_link_libraries(vantage_server
  PUBLIC vantage_options vantage_engine vantage_render vantage_api
  PRIVATE nlohmann_json::nlohmann_json)

add_executable(vantage src/main.cpp)
target_link_libraries(vantage PRIVATE vantage_server CLI11::CLI11)
# The executable lands at build/vantage, as the README says.
set_target_properties(vantage PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
