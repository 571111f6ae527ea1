# Unit tests of the daemon's protocol codecs and servers (real sockets on 127.0.0.1).
pv_add_test(test_robot_codec SOURCES test_robot_codec.cpp DEPS pv_servers)
pv_add_test(test_robot_server SOURCES test_robot_server.cpp DEPS pv_servers)
