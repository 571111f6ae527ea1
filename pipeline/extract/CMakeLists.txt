pv_add_library(pv_extract SOURCES extract.cpp DEPS pv_stereo pv_config)
