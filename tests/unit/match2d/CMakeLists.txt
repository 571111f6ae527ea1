# Unit tests of match2d.
pv_add_test(test_match2d SOURCES test_match.cpp test_sort2d.cpp DEPS pv_match2d)
