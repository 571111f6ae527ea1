pv_add_test(test_scene SOURCES test_scene_bundle.cpp DEPS pv_scene)
