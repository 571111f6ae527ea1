# Unit tests of match2d; test_cli runs the real pickvision binary.
pv_add_test(test_match2d SOURCES test_match.cpp test_sort2d.cpp test_cli.cpp DEPS pv_match2d pv_sort2d_stages)
if(TARGET pickvision)
  add_dependencies(test_match2d pickvision)
endif()
