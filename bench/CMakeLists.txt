add_executable(bench_load bench_load.cpp)
target_link_libraries(bench_load PRIVATE vantage_engine benchmark::benchmark)
target_compile_definitions(bench_load PRIVATE VANTAGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_roi bench_roi.cpp ${PROJECT_SOURCE_DIR}/tests/engine/mesh_builders.cpp)
target_include_directories(bench_roi PRIVATE ${PROJECT_SOURCE_DIR}/tests/engine)
target_link_libraries(bench_roi PRIVATE vantage_engine)
target_compile_definitions(bench_roi PRIVATE VANTAGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_views bench_views.cpp)
target_link_libraries(bench_views PRIVATE vantage_engine)
target_compile_definitions(bench_views PRIVATE VANTAGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_render bench_render.cpp)
target_link_libraries(bench_render PRIVATE vantage_render vantage_engine embree TBB::tbb)
target_compile_definitions(bench_render PRIVATE VANTAGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(load_http load_http.cpp)
target_link_libraries(load_http PRIVATE PkgConfig::HTTPLIB)

add_executable(bench_upright bench_upright.cpp)
target_include_directories(bench_upright PRIVATE ${PROJECT_SOURCE_DIR}/tests/engine)
target_link_libraries(bench_upright PRIVATE vantage_engine nlohmann_json::nlohmann_json)
target_compile_definitions(bench_upright PRIVATE VANTAGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The whole request against a baseline binary (issue 21).
add_executable(compare_baseline compare_baseline.cpp)
target_link_libraries(compare_baseline PRIVATE vantage_engine nlohmann_json::nlohmann_json)
target_compile_definitions(compare_baseline PRIVATE VANTAGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}" VANTAGE_BINARY_DIR="${PROJECT_BINARY_DIR}")
