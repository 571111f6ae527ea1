add_subdirectory(sim)
add_subdirectory(pickvision)
add_subdirectory(gvsim)
