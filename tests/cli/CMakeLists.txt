add_test(NAME cli_contract
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.sh $<TARGET_FILE:vantage> ${PROJECT_SOURCE_DIR}/../shared/models)
add_test(NAME serve_signals
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_serve.sh $<TARGET_FILE:vantage> ${PROJECT_SOURCE_DIR}/../shared/models)
add_test(NAME scaleout_processes
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_scaleout.sh $<TARGET_FILE:vantage> ${PROJECT_SOURCE_DIR}/../shared/models)
add_test(NAME startup_no_oiio
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_startup.sh $<TARGET_FILE:vantage> ${PROJECT_SOURCE_DIR}/../shared/models)
