# Benchmarks: recognition. run_bench.sh drives simulate + eval + the NCC peer (docs/recognition.md).
add_executable(bench_ncc_baseline bench_ncc_baseline.cpp)
target_include_directories(bench_ncc_baseline PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_ncc_baseline PRIVATE pv_detector pv_scene pv_config ${OpenCV_LIBS})
