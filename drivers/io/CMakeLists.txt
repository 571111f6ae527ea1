pv_add_library(pv_io SOURCES placeholder.cpp DEPS pv_common pv_config PkgConfig::MODBUS)
