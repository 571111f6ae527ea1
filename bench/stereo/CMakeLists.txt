# Benchmarks: stereo (plain executable printing a markdown table; see docs/range.md).
if(PV_BUILD_TESTS)
  add_executable(bench_range bench_range.cpp)
  target_include_directories(bench_range PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(bench_range PRIVATE pv_stereo pv_stereo_synth pv_sim pv_scene pv_config)
endif()
