# Integration tests: the Aravis back-end against pickvision-gvsim cameras over real GVCP/GVSP
# in a private network namespace. Each test runs in its own namespace; where namespaces are
# not permitted the wrapper exits 77 and CTest reports the test as skipped.
add_executable(test_gige test_gige.cpp process.cpp modbus_server.cpp)
target_include_directories(test_gige PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(test_gige PRIVATE pv_drivers pv_scene pv_common PkgConfig::MODBUS GTest::gtest GTest::gtest_main)
target_compile_definitions(test_gige PRIVATE
  PV_BINARY_DIR="${PROJECT_BINARY_DIR}" PV_GVSIM="$<TARGET_FILE:pickvision-gvsim>")
add_dependencies(test_gige pickvision-gvsim)

foreach(t TwoCamerasDeliverTheScenesPairedByTrigger RoiAndMono16AreServedAsConfigured
          FramesStillArriveWithPacketLoss AKilledCameraIsLostAndReopenRestoresStreaming
          TheProjectorCoilSwitchesBetweenPatternAndGray)
  add_test(NAME gige.${t}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_in_netns.sh $<TARGET_FILE:test_gige> --gtest_filter=Gige.${t})
  set_tests_properties(gige.${t} PROPERTIES LABELS "integration" SKIP_RETURN_CODE 77 TIMEOUT 60)
endforeach()
