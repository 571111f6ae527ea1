# Precise positioning (M2) in a metric top view of the candidates' layer.
pv_add_library(pv_position SOURCES top_view.cpp sides.cpp plane_step.cpp position.cpp DEPS pv_contour pv_extract pv_scene pv_config ${OpenCV_LIBS})
