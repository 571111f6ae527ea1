# pickvision-gvsim: GigE Vision camera simulator on Aravis's ArvGvFakeCamera.
pv_add_library(pv_gvsim_core SOURCES scene_sequence.cpp coil_reader.cpp
  DEPS pv_scene pv_common PkgConfig::MODBUS)
add_executable(pickvision-gvsim main.cpp)
target_link_libraries(pickvision-gvsim PRIVATE pv_gvsim_core PkgConfig::ARAVIS CLI11::CLI11)
install(TARGETS pickvision-gvsim RUNTIME DESTINATION bin)
