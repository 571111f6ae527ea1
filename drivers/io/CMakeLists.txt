# Projector I/O: the Modbus TCP client that switches the pattern projector, a virtual coil
# for replay cells, and the I/O module simulator behind `pickvision iosim`.
pv_add_library(pv_io SOURCES modbus_projector.cpp io_module_sim.cpp
  DEPS pv_common pv_config PkgConfig::MODBUS spdlog::spdlog)
