# Top-layer extraction (M1): orthographic height map, highest layer, silhouette matching.
pv_add_library(pv_extract SOURCES height_map.cpp silhouette.cpp extract.cpp DEPS pv_contour pv_stereo pv_config)
