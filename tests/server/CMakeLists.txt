add_executable(server_tests test_http.cpp test_http_formats.cpp test_hardening.cpp test_redis.cpp
                            ${PROJECT_SOURCE_DIR}/tests/engine/format_writers.cpp)
target_include_directories(server_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/engine)
target_link_libraries(server_tests PRIVATE vantage_server PkgConfig::HTTPLIB OpenSSL::Crypto
                                           nlohmann_json::nlohmann_json ZLIB::ZLIB GTest::gtest_main)
target_compile_definitions(server_tests PRIVATE VANTAGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
include(GoogleTest)
gtest_discover_tests(server_tests DISCOVERY_TIMEOUT 60)

# The web page in headless Chromium (Selenium). Debian's python3-selenium lives in Debian's
# Python, so /usr/bin/python3 is preferred to another python3 earlier on the PATH. Skipped (77)
# when Chromium, its driver, Selenium or ../shared is absent; screenshots in
# build/test-artifacts/page/.
find_program(VANTAGE_SYSTEM_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT VANTAGE_SYSTEM_PYTHON3)
  set(VANTAGE_SYSTEM_PYTHON3 python3)
endif()
add_test(NAME page_browser
         COMMAND ${VANTAGE_SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_page.py $<TARGET_FILE:vantage>
                 ${PROJECT_SOURCE_DIR}/../shared/models ${CMAKE_BINARY_DIR}/test-artifacts/page)
set_tests_properties(page_browser PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
