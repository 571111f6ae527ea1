pv_add_library(pv_drivers
  SOURCES camera.cpp camera_factory.cpp pairing.cpp
          aravis/aravis_camera.cpp aravis/pixel_format.cpp
          v4l2/v4l2_camera.cpp v4l2/v4l2_formats.cpp
          replay/replay_camera.cpp
  DEPS pv_common pv_config ${OpenCV_LIBS} PkgConfig::ARAVIS)
add_subdirectory(io)
