# Gradient-direction contour matching kernels (direction codes, dilation, similarity S), shared by positioning and the shape matcher.
pv_add_library(pv_contour SOURCES placeholder.cpp DEPS pv_config pv_scene ${OpenCV_LIBS})
