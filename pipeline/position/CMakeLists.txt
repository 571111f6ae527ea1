pv_add_library(pv_position SOURCES position.cpp DEPS pv_contour pv_extract pv_scene pv_config)
