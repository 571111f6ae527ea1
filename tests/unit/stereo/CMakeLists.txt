# Unit tests of stereo (the range stage, its kernels, PFM files).
add_library(pv_stereo_synth STATIC synthetic_scene.cpp)
target_include_directories(pv_stereo_synth PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pv_stereo_synth PUBLIC pv_config ${OpenCV_LIBS})

pv_add_test(test_stereo
  SOURCES test_range_stage.cpp
  DEPS pv_stereo pv_stereo_synth)
