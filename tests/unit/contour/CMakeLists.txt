# Unit tests of contour.
