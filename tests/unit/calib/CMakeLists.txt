# Unit tests of calib.
pv_add_test(test_calib SOURCES test_plane_calibration.cpp DEPS pv_calib)
