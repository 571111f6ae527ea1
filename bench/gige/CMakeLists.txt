# Benchmarks: gige. Run inside the tests' network namespace (see bench_gige.cpp).
if(PV_BUILD_TOOLS)
  add_executable(bench_gige bench_gige.cpp ${PROJECT_SOURCE_DIR}/tests/integration/gige/process.cpp)
  target_include_directories(bench_gige PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(bench_gige PRIVATE pv_drivers pv_scene pv_common)
  target_compile_definitions(bench_gige PRIVATE PV_GVSIM="$<TARGET_FILE:pickvision-gvsim>")
  add_dependencies(bench_gige pickvision-gvsim)
endif()
