# Benchmarks: daemon (pipeline latency, overlap with robot motion, throughput, memory).
add_executable(bench_daemon bench_daemon.cpp)
target_include_directories(bench_daemon PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_daemon PRIVATE pv_runtime pv_io pv_drivers pv_scene pv_config CLI11::CLI11 spdlog::spdlog)
