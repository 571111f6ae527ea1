# pickvisiond: lifecycle, the CellService on the live pipeline; servers in servers/.
add_subdirectory(servers)
pv_add_library(pv_daemon SOURCES live_cell.cpp snapshots.cpp
  DEPS pv_runtime pv_scene pv_config pv_common nlohmann_json::nlohmann_json spdlog::spdlog)
add_executable(pickvisiond main.cpp daemon.cpp)
target_link_libraries(pickvisiond PRIVATE pv_sort2d_stages pv_daemon pv_servers pv_runtime pv_io pv_drivers
  CLI11::CLI11 spdlog::spdlog PkgConfig::SYSTEMD)
install(TARGETS pickvisiond RUNTIME DESTINATION bin)
