# 2-D sorting mode: NCC and shape template matching, part classification.
pv_add_library(pv_match2d SOURCES placeholder.cpp DEPS pv_config pv_scene ${OpenCV_LIBS})
