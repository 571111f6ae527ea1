# Unit tests of position: rendered gray images of a calibrated camera with known poses.
pv_add_test(test_position SOURCES test_position.cpp DEPS pv_position)
pv_add_test(test_sides SOURCES test_sides.cpp DEPS pv_position)
