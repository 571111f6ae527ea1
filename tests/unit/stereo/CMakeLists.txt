# Unit tests of stereo (the range stage, its kernels, PFM files).
add_library(pv_stereo_synth STATIC synthetic_scene.cpp top_faces.cpp)
target_include_directories(pv_stereo_synth PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pv_stereo_synth PUBLIC pv_stereo pv_scene pv_config ${OpenCV_LIBS})

pv_add_test(test_stereo
  SOURCES test_range_stage.cpp test_kernels.cpp test_pfm.cpp test_rectify.cpp
  DEPS pv_stereo pv_stereo_synth)

# Runs the real pickvision binary.
pv_add_test(test_stereo_cli
  SOURCES test_cli_disparity.cpp
  DEPS pv_stereo pv_stereo_synth
  LABELS integration)
add_dependencies(test_stereo_cli pickvision)

# On scenes of the cell simulator (renders at the reference 1280x1024).
pv_add_test(test_stereo_sim
  SOURCES test_range_sim.cpp
  DEPS pv_stereo pv_stereo_synth pv_sim)
