# Kernels and stages of the recognition; one library per area (each area's CMakeLists.txt).
pv_add_library(pv_scene SOURCES scene_bundle.cpp DEPS pv_common nlohmann_json::nlohmann_json)
add_subdirectory(contour)
add_subdirectory(stereo)
add_subdirectory(extract)
add_subdirectory(position)
add_subdirectory(runtime)
add_subdirectory(calib)
add_subdirectory(match2d)
add_subdirectory(identify)
# The depalletizing detector used by the CLI (detect/eval) and by the daemon's stages.
pv_add_library(pv_detector SOURCES detector.cpp truth_match.cpp DEPS pv_stereo pv_extract pv_position pv_scene pv_config)
