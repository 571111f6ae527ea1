pv_add_library(pv_sim SOURCES placeholder.cpp DEPS pv_config pv_scene ${OpenCV_LIBS})
