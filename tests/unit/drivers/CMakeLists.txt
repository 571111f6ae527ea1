# Unit tests of drivers: pairing, format conversions, config keys, back-end errors, the
# Aravis back-end on Aravis's in-process fake camera, and the GigE simulator's sequence.
pv_add_test(test_pairing SOURCES test_pairing.cpp DEPS pv_drivers)
pv_add_test(test_v4l2_formats SOURCES test_v4l2_formats.cpp DEPS pv_drivers)
pv_add_test(test_camera_backends SOURCES test_camera_backends.cpp DEPS pv_drivers)
pv_add_test(test_camera_config SOURCES test_camera_config.cpp DEPS pv_config)
if(PV_BUILD_TOOLS)
  pv_add_test(test_gvsim_sequence SOURCES test_gvsim_sequence.cpp DEPS pv_gvsim_core)
endif()
