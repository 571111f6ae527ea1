# Unit tests of runtime: queues, frame pool, result store, pipeline, replay camera, projector
# client, the cell service; the no-allocation proofs run in binaries of their own (they
# replace malloc: alloc_counter.cpp).
pv_add_test(test_runtime
  SOURCES test_spsc_queue.cpp test_frame_pool.cpp test_pipeline.cpp test_replay_camera.cpp test_projector.cpp
          test_live_cell.cpp test_single_camera.cpp
  DEPS pv_daemon pv_runtime pv_io pv_drivers pv_scene)
target_include_directories(test_runtime PRIVATE ${PROJECT_SOURCE_DIR})
pv_add_test(test_runtime_no_allocation SOURCES test_no_allocation.cpp alloc_counter.cpp
  DEPS pv_runtime pv_io pv_drivers pv_scene)
# The real depalletizing stages on simulated scenes: 640x512 by default, 1280x1024 (the
# simulator's default size) in the slow variant.
pv_add_test(test_runtime_no_allocation_real SOURCES test_no_allocation_real.cpp alloc_counter.cpp
  DEPS pv_runtime pv_io pv_drivers pv_scene pv_sim)
# (One CTest entry for the whole binary: pv_add_test's LABELS reach gtest_discover_tests as
# "LABELS unit slow", which sets only "unit".)
add_executable(test_runtime_no_allocation_real_full test_no_allocation_real.cpp alloc_counter.cpp)
target_link_libraries(test_runtime_no_allocation_real_full PRIVATE pv_runtime pv_io pv_drivers pv_scene pv_sim
  GTest::gtest GTest::gtest_main)
target_compile_definitions(test_runtime_no_allocation_real_full PRIVATE PV_NOALLOC_WIDTH=1280)
add_test(NAME NoAllocationRealStagesFullSize COMMAND test_runtime_no_allocation_real_full)
set_tests_properties(NoAllocationRealStagesFullSize PROPERTIES LABELS "unit;slow" TIMEOUT 600)
# dladdr names the pickvision function behind each allocation.
set_target_properties(test_runtime_no_allocation_real test_runtime_no_allocation_real_full PROPERTIES ENABLE_EXPORTS ON)
# The stages' replacements of allocating OpenCV calls, against OpenCV.
pv_add_test(test_runtime_opencv_equivalence SOURCES test_opencv_equivalence.cpp DEPS pv_extract pv_position pv_contour)
