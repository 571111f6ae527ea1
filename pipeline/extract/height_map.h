#pragma once
// Orthographic top view of the range data: robot-frame points resampled onto a fixed XY grid
// (a box's top face becomes an exact rectangle of the model's size), and the highest layer
// in its height histogram. Free functions; they write only into the buffers they are given.

#include <optional>
#include <vector>

#include <opencv2/core.hpp>

namespace pv::extract {

// Cell (c, r) covers robot x in [x0 + c*cell, x0 + (c+1)*cell), y likewise with rows; so the
// grid's x axis is the robot x axis and its row axis the robot y axis (no mirror of angles:
// an angle measured in the grid with equation (2) of the contour kernels is a robot rz).
struct GridSpec {
  double x0 = 0, y0 = 0, cellMm = 10;
  int cols = 0, rows = 0;
  cv::Point2d centre(double c, double r) const { return {x0 + (c + 0.5) * cellMm, y0 + (r + 0.5) * cellMm}; }
  cv::Point2d toCell(double x, double y) const { return {(x - x0) / cellMm - 0.5, (y - y0) / cellMm - 0.5}; }
};

// Camera-frame points (CV_32FC3, NaN invalid) to robot-frame points (same layout). Returns the
// number of valid points; `lo`/`hi` receive the XY bounding box of the valid ones.
int pointsToRobot(const cv::Mat& camPoints, const cv::Matx44d& camToRobot, cv::Mat& robot, cv::Point2d& lo,
                  cv::Point2d& hi);

// Grid over [lo, hi] plus `marginMm`, at most maxCells per side (the cell grows beyond that).
GridSpec makeGrid(cv::Point2d lo, cv::Point2d hi, double cellMm, double marginMm, int maxCells);

// height (CV_32F, grid size): the highest z of the points falling in each cell; NaN if none.
void splatHeights(const cv::Mat& robot, const GridSpec& grid, cv::Mat& height);

// mean (CV_32F, grid size): the mean z of the points falling in each cell, NaN if none; count
// (CV_32S) is scratch. The highest z of a few noisy points lies above the surface by about
// the noise: heights are measured on this map, the layer is found on the other.
void splatMeanHeights(const cv::Mat& robot, const GridSpec& grid, cv::Mat& mean, cv::Mat& count);

// Fills empty cells that have at least `minNeighbours` non-empty 8-neighbours with the median of
// those, `passes` times (closes the gaps between the samples of a coarse range image).
void fillHoles(cv::Mat& height, int passes, int minNeighbours, cv::Mat& scratch);

struct Layer {
  double z = 0;      // mean height of the layer's cells, mm
  int support = 0;   // cells within +-windowMm of z
};

// The highest height at which at least `minSupport` cells lie within +-windowMm: scanning the
// histogram (bins of binMm) from the top, the first window that reaches the support, then
// climbing to its local maximum. Isolated outliers above the layer never reach the support.
std::optional<Layer> findTopLayer(const cv::Mat& height, double binMm, double windowMm, int minSupport,
                                  std::vector<int>& hist);

}  // namespace pv::extract
