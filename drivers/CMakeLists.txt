pv_add_library(pv_drivers SOURCES camera.cpp camera_factory.cpp DEPS pv_common pv_config ${OpenCV_LIBS})
