# pickvisiond: lifecycle, the CellService on the live pipeline; servers in servers/.
add_subdirectory(servers)
