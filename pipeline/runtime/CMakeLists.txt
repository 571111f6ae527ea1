# Daemon runtime: frame pool, bounded SPSC queues, stage threads, result store.
pv_add_library(pv_runtime SOURCES placeholder.cpp DEPS pv_config pv_scene ${OpenCV_LIBS})
