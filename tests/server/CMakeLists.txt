add_executable(server_tests test_http.cpp test_hardening.cpp test_redis.cpp)
target_link_libraries(server_tests PRIVATE vantage_server PkgConfig::HTTPLIB OpenImageIO::OpenImageIO OpenSSL::Crypto
                                           nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(server_tests PRIVATE VANTAGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
include(GoogleTest)
gtest_discover_tests(server_tests DISCOVERY_TIMEOUT 60)
