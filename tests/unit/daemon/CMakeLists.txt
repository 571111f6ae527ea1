# Unit tests of the daemon's protocol codecs and servers (real sockets on 127.0.0.1).
pv_add_test(test_robot_codec SOURCES test_robot_codec.cpp DEPS pv_servers)
pv_add_test(test_robot_server SOURCES test_robot_server.cpp DEPS pv_servers)
pv_add_test(test_plc_map SOURCES test_plc_map.cpp DEPS pv_servers)
pv_add_test(test_plc_server SOURCES test_plc_server.cpp DEPS pv_servers)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
pv_add_test(test_http_server SOURCES test_http_server.cpp DEPS pv_servers PkgConfig::CPP_HTTPLIB)
pv_add_test(test_allow_list SOURCES test_allow_list.cpp DEPS pv_servers)
