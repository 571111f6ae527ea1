# Gradient-direction contour matching kernels (direction codes, dilation, similarity S, sub-pixel
# fit), shared by positioning and the shape matcher. Header: contour.h.
pv_add_library(pv_contour SOURCES edges.cpp similarity.cpp fit.cpp DEPS ${OpenCV_LIBS})
