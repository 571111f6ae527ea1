# Benchmarks: match2d (plain executables printing figures; never in the default test run).
add_executable(bench_match2d bench_match.cpp)
target_include_directories(bench_match2d PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_match2d PRIVATE pv_match2d opencv_rgbd)
add_executable(bench_sort2d bench_sort2d.cpp)
target_include_directories(bench_sort2d PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_sort2d PRIVATE pv_match2d)
