#pragma once
// Buffers for a steady state without allocation: a Mat whose size follows the scene (a grid
// over the layer's extent, a top view over the candidates) is a view of a store that is
// reallocated only to grow, so nothing is allocated once the largest scene was seen.

#include <algorithm>

#include <opencv2/core.hpp>

namespace pv {

// A view of `store` of `size` and `type`; `store` grows (and changes type) when it must.
inline cv::Mat grownView(cv::Mat& store, cv::Size size, int type) {
  if (store.type() != type || store.cols < size.width || store.rows < size.height)
    store.create(std::max(size.height, store.rows), std::max(size.width, store.cols), type);
  return store(cv::Rect(0, 0, size.width, size.height));
}

}  // namespace pv
