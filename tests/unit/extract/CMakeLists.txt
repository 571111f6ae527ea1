# Unit tests of extract: synthetic height maps (touching boxes, holes, partial layer, empty pallet).
pv_add_test(test_extract SOURCES test_extract.cpp DEPS pv_extract)
