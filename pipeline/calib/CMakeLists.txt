# Calibration algorithms: stereo (chessboard), camera-to-robot (rigid 3-D), image-to-robot (planar affine).
pv_add_library(pv_calib
  SOURCES plane_calibration.cpp rigid_fit.cpp affine_fit.cpp epipolar.cpp stereo_calibration.cpp pair_table.cpp stereo_views.cpp view_rejection.cpp camera_calibration.cpp
  DEPS pv_config pv_scene ${OpenCV_LIBS} Eigen3::Eigen nlohmann_json::nlohmann_json)
