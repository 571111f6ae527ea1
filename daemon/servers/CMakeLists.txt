# Robot TCP server, PLC Modbus server, HTTP status/metrics and their socket-free codecs.
pv_add_library(pv_servers SOURCES placeholder.cpp DEPS pv_common pv_config pv_scene)
