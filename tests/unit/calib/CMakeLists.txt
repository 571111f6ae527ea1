# Unit tests of calib: the fitting kernels against exact synthetic data, the file formats,
# and the stereo calibration on the real chessboard pairs of Debian's opencv-doc.
pv_add_test(test_calib
  SOURCES test_plane_calibration.cpp test_rigid_fit.cpp test_affine_fit.cpp test_epipolar.cpp test_pair_table.cpp
          test_stereo_calibration.cpp
  DEPS pv_calib)

# The real pickvision binary on the real pairs (a few seconds: each stereo run detects 26
# boards and calibrates).
if(TARGET pickvision)
  pv_add_test(test_calibrate_cli SOURCES test_calibrate_cli.cpp
    DEPS pv_calib pv_config nlohmann_json::nlohmann_json LABELS integration)
  add_dependencies(test_calibrate_cli pickvision)
endif()
