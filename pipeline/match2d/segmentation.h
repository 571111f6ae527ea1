#pragma once
// Part segmentation of the 2-D sorting mode: the threshold of the seed's equation (2),
// I_thr = 0.5 (object histogram peak + background histogram peak), and the parts as
// connected regions of the thresholded image.

#include <vector>

#include <opencv2/core.hpp>

namespace pv::match2d {

struct HistogramSplit {
  int background = 0;  // gray level of the background peak (the highest one)
  int object = 0;      // gray level of the object peak (highest peak well apart from it)
  int threshold = 0;   // (background + object) / 2, rounded down
  bool objectBright = true;
  bool valid = false;  // false when the histogram has a single peak
};

// Peaks of the 8-bit histogram smoothed over a few levels; the object peak is the highest
// local maximum at least minSeparation levels from the background peak.
HistogramSplit histogramThreshold(const cv::Mat& gray, int minSeparation = 24);

struct PartBlob {
  cv::Rect box;
  cv::Point2d centroid;  // centre of gravity of the region, pixels
  int area = 0;
};

// Regions on the object side of `threshold` (opened by `openRadius` to drop specks) with
// area in [minArea, maxArea], largest first. Holes inside a part belong to it.
std::vector<PartBlob> segmentParts(const cv::Mat& gray, int threshold, bool objectBright, int minArea,
                                   int maxArea, int openRadius, cv::Mat* binary = nullptr);

}  // namespace pv::match2d
