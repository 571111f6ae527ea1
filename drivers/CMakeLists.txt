pv_add_library(pv_drivers
  SOURCES camera.cpp camera_factory.cpp aravis/aravis_camera.cpp v4l2/v4l2_camera.cpp replay/replay_camera.cpp
  DEPS pv_common pv_config ${OpenCV_LIBS})
add_subdirectory(io)
