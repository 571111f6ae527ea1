# Robot TCP server, PLC Modbus server, HTTP status/metrics and their socket-free codecs.
pv_add_library(pv_servers
  SOURCES protocol_codes.cpp robot_codec.cpp robot_session.cpp net.cpp metrics_text.cpp
          robot_server.cpp plc_map.cpp
  DEPS pv_common pv_config pv_scene nlohmann_json::nlohmann_json Threads::Threads)
