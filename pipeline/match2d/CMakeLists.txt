# 2-D sorting mode: NCC and shape template matching, part classification.
pv_add_library(pv_match2d
  SOURCES match_types.cpp search_grid.cpp ncc_kernel.cpp ncc_matcher.cpp shape_kernel.cpp
          shape_matcher.cpp segmentation.cpp sort2d_job.cpp sort2d_teach.cpp
  DEPS pv_contour pv_calib pv_config pv_scene ${OpenCV_LIBS})
# The inner correlation loops are reductions: let the compiler vectorize them.
target_compile_options(pv_match2d PRIVATE -fopenmp-simd)
# The sort2d job as daemon pipeline stages (pickvisiond links it; see sort2d_stages.h).
pv_add_library(pv_sort2d_stages SOURCES sort2d_stages.cpp DEPS pv_match2d pv_runtime)
