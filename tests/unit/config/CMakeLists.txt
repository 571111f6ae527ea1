pv_add_test(test_config SOURCES test_cell_config.cpp test_calibration.cpp DEPS pv_config)
