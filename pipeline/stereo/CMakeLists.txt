pv_add_library(pv_stereo
  SOURCES range.cpp matcher.cpp rectify.cpp disparity_kernels.cpp pfm.cpp
  DEPS pv_config pv_common ${OpenCV_LIBS})
