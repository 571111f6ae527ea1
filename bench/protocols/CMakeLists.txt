# Protocol server figures against peers (cpp-httplib, a plain libmodbus server loop).
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
add_executable(bench_protocols bench_protocols.cpp)
target_link_libraries(bench_protocols PRIVATE pv_servers PkgConfig::CPP_HTTPLIB PkgConfig::MODBUS)
