# Unit tests of the cell simulator.
pv_add_test(test_sim SOURCES test_simulator.cpp test_projection.cpp DEPS pv_sim pv_config pv_scene)
