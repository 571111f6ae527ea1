# Black-box tests: the real binaries against real peers (pymodbus, mbpoll, Aravis fake
# cameras, sockets). Each runs under CTest with label "integration".
add_subdirectory(cli)
add_subdirectory(daemon)
add_subdirectory(gige)
add_subdirectory(sort2d)
