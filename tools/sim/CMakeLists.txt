pv_add_library(pv_sim
  SOURCES camera_model.cpp raycast.cpp materials.cpp scene_gen.cpp render.cpp simulator.cpp
  DEPS pv_config pv_scene pv_common ${OpenCV_LIBS})
