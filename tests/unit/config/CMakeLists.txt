pv_add_test(test_config SOURCES test_cell_config.cpp test_calibration.cpp test_single_camera.cpp DEPS pv_config)
