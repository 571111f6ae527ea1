// Gradient-direction contour matching kernels (direction codes, dilation, similarity S), shared by positioning and the shape matcher.
