pv_add_library(pv_stereo SOURCES range.cpp DEPS pv_config ${OpenCV_LIBS})
