pv_add_library(pv_common
  SOURCES error.cpp files.cpp
  DEPS ${OpenCV_LIBS} spdlog::spdlog Threads::Threads)
