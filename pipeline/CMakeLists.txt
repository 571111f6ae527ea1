# Kernels and stages of the recognition. Each area is its own library so that tests and
# benchmarks link only what they exercise.
pv_add_library(pv_scene SOURCES scene_bundle.cpp DEPS pv_common nlohmann_json::nlohmann_json)
pv_add_library(pv_stereo SOURCES stereo/range.cpp DEPS pv_config ${OpenCV_LIBS})
pv_add_library(pv_extract SOURCES extract/extract.cpp DEPS pv_stereo pv_config)
pv_add_library(pv_position SOURCES position/position.cpp DEPS pv_extract pv_scene pv_config)
pv_add_library(pv_detector SOURCES detector.cpp DEPS pv_stereo pv_extract pv_position pv_scene)
add_subdirectory(match2d)
add_subdirectory(identify)
