# Robot TCP server, PLC Modbus server, HTTP status/metrics and their socket-free codecs.
pv_add_library(pv_servers
  SOURCES protocol_codes.cpp robot_codec.cpp robot_session.cpp net.cpp metrics_text.cpp
          robot_server.cpp plc_map.cpp plc_server.cpp
          http_server.cpp
  DEPS pv_common pv_config pv_scene nlohmann_json::nlohmann_json PkgConfig::MODBUS Threads::Threads)
# Debian builds cpp-httplib as a shared library; its pkg-config flags must match that build.
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
target_link_libraries(pv_servers PRIVATE PkgConfig::CPP_HTTPLIB)
