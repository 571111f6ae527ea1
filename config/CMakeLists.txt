pv_add_library(pv_config
  SOURCES yaml_reader.cpp calibration.cpp cell_config.cpp models.cpp camera_config.cpp
          projector_config.cpp range_params.cpp recognition_params.cpp daemon_config.cpp
  DEPS pv_common yaml-cpp::yaml-cpp ${OpenCV_LIBS})
