pv_add_test(test_common SOURCES test_angles.cpp test_files.cpp DEPS pv_common)
