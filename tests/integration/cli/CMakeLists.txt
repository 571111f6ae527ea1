# Integration tests: cli. The real binaries on simulated scenes.
add_test(NAME cli_detect_eval COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_detect_eval.sh $<TARGET_FILE:pickvision>)
set_tests_properties(cli_detect_eval PROPERTIES LABELS "integration" TIMEOUT 300)
