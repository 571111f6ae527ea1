# Daemon runtime: frame pool, bounded SPSC queues, acquisition and stage threads, result store.
pv_add_library(pv_runtime SOURCES frame_pool.cpp result_store.cpp stages.cpp pipeline.cpp
  DEPS pv_detector pv_drivers pv_io pv_scene pv_config spdlog::spdlog ${OpenCV_LIBS})
target_include_directories(pv_runtime PUBLIC ${READERWRITERQUEUE_INCLUDE_DIR})
