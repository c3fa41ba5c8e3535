add_executable(server_tests test_http.cpp test_http_formats.cpp test_hardening.cpp test_redis.cpp
                            ${PROJECT_SOURCE_DIR}/tests/engine/format_writers.cpp)
target_include_directories(server_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/engine)
target_link_libraries(server_tests PRIVATE vantage_server PkgConfig::HTTPLIB OpenImageIO::OpenImageIO OpenSSL::Crypto
                                           nlohmann_json::nlohmann_json ZLIB::ZLIB GTest::gtest_main)
target_compile_definitions(server_tests PRIVATE VANTAGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
include(GoogleTest)
gtest_discover_tests(server_tests DISCOVERY_TIMEOUT 60)
