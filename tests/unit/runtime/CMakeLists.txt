# Unit tests of runtime: queues, frame pool, result store, pipeline, replay camera, projector
# client, the cell service; the no-allocation proof runs in its own binary (it replaces malloc).
pv_add_test(test_runtime
  SOURCES test_spsc_queue.cpp test_frame_pool.cpp test_pipeline.cpp test_replay_camera.cpp test_projector.cpp
          test_live_cell.cpp test_single_camera.cpp
  DEPS pv_daemon pv_runtime pv_io pv_drivers pv_scene)
target_include_directories(test_runtime PRIVATE ${PROJECT_SOURCE_DIR})
pv_add_test(test_runtime_no_allocation SOURCES test_no_allocation.cpp DEPS pv_runtime pv_io pv_drivers pv_scene)
