add_executable(pickvision
  main.cpp cmd_simulate.cpp cmd_detect.cpp cmd_eval.cpp cmd_disparity.cpp cmd_match.cpp
  cmd_calibrate.cpp cmd_teach.cpp cmd_iosim.cpp)
target_include_directories(pickvision PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(pickvision PRIVATE
  pv_detector pv_sim pv_stereo pv_calib pv_match2d pv_io pv_scene pv_config pv_common
  CLI11::CLI11 spdlog::spdlog)
install(TARGETS pickvision RUNTIME DESTINATION bin)
