# Unit tests of contour: every fast kernel against its reference, and pose accuracy on rendered images.
pv_add_test(test_contour SOURCES test_contour.cpp DEPS pv_contour)
