# Integration test: pickvisiond runs 2-D sorting jobs on a single (replay) camera. The scenes
# come from the parts generator of the match2d unit tests; the jobs are taught and the plane
# calibrated with the real pickvision CLI; mbpoll plays the PLC.
add_executable(pv_sort2d_scenes sort2d_scenes.cpp)
target_link_libraries(pv_sort2d_scenes PRIVATE pv_common nlohmann_json::nlohmann_json)
target_include_directories(pv_sort2d_scenes PRIVATE ${PROJECT_SOURCE_DIR})

add_test(NAME daemon_sort2d
  COMMAND ${CMAKE_COMMAND} -E env PV_DAEMON=$<TARGET_FILE:pickvisiond> PV_PICKVISION=$<TARGET_FILE:pickvision>
          PV_SORT2D_SCENES=$<TARGET_FILE:pv_sort2d_scenes> PYTHONPATH=${PROJECT_SOURCE_DIR}/tests/integration/daemon
          /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_sort2d_daemon.py)
set_tests_properties(daemon_sort2d PROPERTIES LABELS integration TIMEOUT 180)
