# Unit tests of position: rendered gray images of a calibrated camera with known poses.
pv_add_test(test_position SOURCES test_position.cpp DEPS pv_position)
pv_add_test(test_sides SOURCES test_sides.cpp DEPS pv_position)
pv_add_test(test_plane_step SOURCES test_plane_step.cpp DEPS pv_position)
# On scenes of the cell simulator (renders at the reference 1280x1024).
pv_add_test(test_position_sim SOURCES test_position_sim.cpp DEPS pv_detector pv_sim)
