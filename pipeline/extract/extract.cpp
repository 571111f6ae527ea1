#include "pipeline/extract/extract.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "common/angles.h"
#include "common/grown_view.h"

namespace pv {
namespace {

constexpr double kSizeVariants[] = {0.98, 0.99, 1.0, 1.01, 1.02};
constexpr int kMaxGridCells = 1024;
constexpr double kHistBinMm = 5;
constexpr double kLayerWindowMm = 15;
constexpr double kMaxOverlap = 0.15;      // share of a hypothesis that may overlap accepted ones
constexpr double kDuplicateShift = 0.2;    // a candidate this close (share of the width) ...
constexpr double kDuplicateAngleDeg = 15;  // ... and this similar in angle repeats another

double rectArea(const std::array<cv::Point2f, 4>& p) {  // shoelace: contourArea needs a vector
  double a = 0;
  for (int i = 0; i < 4; ++i)
    a += static_cast<double>(p[i].x) * p[(i + 1) % 4].y - static_cast<double>(p[(i + 1) % 4].x) * p[i].y;
  return std::abs(a) / 2;
}

// ---- steady state without allocation: the grid follows the scene's extent, so its Mats are
// views of buffers that only grow (common/grown_view.h), and the 3x3 morphology is done here
// (cv::morphologyEx and cv::getStructuringElement allocate on every call).

// cv::erode / cv::dilate of a CV_8U mask with a 3x3 rectangle and the default border (pixels
// outside the image take no part). In place is fine: the row pass ends before the column pass.
void morph3x3(cv::Mat& m, bool dilate, cv::Mat& tmp) {
  const int rows = m.rows, cols = m.cols;
  auto op = [dilate](std::uint8_t a, std::uint8_t b) { return dilate ? std::max(a, b) : std::min(a, b); };
  for (int y = 0; y < rows; ++y) {
    const std::uint8_t* s = m.ptr<std::uint8_t>(y);
    std::uint8_t* t = tmp.ptr<std::uint8_t>(y);
    for (int x = 0; x < cols; ++x) {
      std::uint8_t v = s[x];
      if (x > 0) v = op(v, s[x - 1]);
      if (x + 1 < cols) v = op(v, s[x + 1]);
      t[x] = v;
    }
  }
  for (int y = 0; y < rows; ++y) {
    const std::uint8_t* a = tmp.ptr<std::uint8_t>(std::max(y - 1, 0));
    const std::uint8_t* b = tmp.ptr<std::uint8_t>(y);
    const std::uint8_t* c = tmp.ptr<std::uint8_t>(std::min(y + 1, rows - 1));
    std::uint8_t* o = m.ptr<std::uint8_t>(y);
    for (int x = 0; x < cols; ++x) o[x] = op(op(a[x], b[x]), c[x]);
  }
}
void open3x3(cv::Mat& m, cv::Mat& tmp) { morph3x3(m, false, tmp), morph3x3(m, true, tmp); }
void close3x3(cv::Mat& m, cv::Mat& tmp) { morph3x3(m, true, tmp), morph3x3(m, false, tmp); }

}  // namespace

Expected<ExtractStage> ExtractStage::create(const StereoCalibration& calib, const std::vector<ModelConfig>& models,
                                            const ExtractParams& params) {
  if (models.empty()) return fail(Errc::kConfig, "extraction needs at least one model");
  ExtractStage s;
  s.camToRobot_ = calib.cameraToRobot;
  s.models_ = models;
  s.params_ = params;
  return s;
}

Expected<void> ExtractStage::extract(const RangeImage& range, std::vector<Candidate>& out) {
  return extractScene(range, &out);
}

Expected<void> ExtractStage::extractLayer(const RangeImage& range) { return extractScene(range, nullptr); }

Expected<void> ExtractStage::extractScene(const RangeImage& range, std::vector<Candidate>* out) {
  if (range.points.type() != CV_32FC3) return fail(Errc::kInvalidArgument, "range image points must be CV_32FC3");
  cv::Point2d lo, hi;
  cv::Mat cam = range.points;
  const int valid = extract::pointsToRobot(cam, camToRobot_, robot_, lo, hi);
  if (out) out->clear();
  layerZ_.reset();
  if (valid == 0) return {};
  if (out) return extractFromRobotPoints(robot_, lo, hi, *out);
  return layerFromRobotPoints(robot_, lo, hi);
}

Expected<void> ExtractStage::extractFromRobotPoints(const cv::Mat& robotPoints, cv::Point2d lo, cv::Point2d hi,
                                                    std::vector<Candidate>& out) {
  out.clear();
  if (auto ok = layerFromRobotPoints(robotPoints, lo, hi); !ok || !layerZ_) return ok;
  taken_.clear();
  resolveLayer(out);
  return {};
}

Expected<void> ExtractStage::layerFromRobotPoints(const cv::Mat& robotPoints, cv::Point2d lo, cv::Point2d hi) {
  if (robotPoints.type() != CV_32FC3) return fail(Errc::kInvalidArgument, "robot points must be CV_32FC3");
  layerZ_.reset();
  grid_ = extract::makeGrid(lo, hi, params_.cellMm, 4 * params_.cellMm, kMaxGridCells);
  if (grid_.cellMm != configuredCell_) {
    std::vector<extract::SilhouetteModel> sm;
    double minArea = 1e300;
    for (const auto& m : models_) {
      sm.push_back({m.sizeMm[0] / grid_.cellMm, m.sizeMm[1] / grid_.cellMm, m.symmetryDeg()});
      minArea = std::min(minArea, sm.back().lengthCells * sm.back().widthCells);
    }
    search_.configure(sm, 2 * params_.angleStepDeg, params_.angleStepDeg,
                      std::vector<double>(std::begin(kSizeVariants), std::end(kSizeVariants)));
    minSupportCells_ = std::max(4, static_cast<int>(0.5 * minArea));
    configuredCell_ = grid_.cellMm;
  }
  const cv::Size gridSize(grid_.cols, grid_.rows);
  height_ = grownView(heightStore_, gridSize, CV_32F);
  meanHeight_ = grownView(meanStore_, gridSize, CV_32F);
  count_ = grownView(countStore_, gridSize, CV_32S);
  scratch_ = grownView(scratchStore_, gridSize, CV_32F);
  mask_ = grownView(maskStore_, gridSize, CV_8U);
  morphTmp_ = grownView(morphStore_, gridSize, CV_8U);
  layerMaskOut_ = grownView(layerStore_, gridSize, CV_8U);
  extract::splatHeights(robotPoints, grid_, height_);
  extract::splatMeanHeights(robotPoints, grid_, meanHeight_, count_);
  extract::fillHoles(height_, 2, 3, scratch_);
  const auto layer = extract::findTopLayer(height_, kHistBinMm, kLayerWindowMm, minSupportCells_, hist_);
  if (!layer || layer->z < params_.minLayerZMm) {
    layerMaskOut_ = cv::Scalar::all(0);
    return {};
  }
  layerZ_ = layer->z;
  // Everything at or above the layer's lower bound: spikes above it are noise of the layer.
  cv::compare(height_, layer->z - params_.layerToleranceMm, mask_, cv::CMP_GE);
  close3x3(mask_, morphTmp_);
  open3x3(mask_, morphTmp_);
  mask_.copyTo(layerMaskOut_);
  return {};
}

void ExtractStage::faceCorners(const Candidate& c, double grow, std::array<cv::Point2f, 4>& out) const {
  const ModelConfig& m = models_[c.modelIndex];
  const cv::Point2d at = grid_.toCell(c.x, c.y);
  extract::rectangleCorners(at.x, at.y, c.rz, m.sizeMm[0] / grid_.cellMm * c.sizeScale + grow,
                            m.sizeMm[1] / grid_.cellMm * c.sizeScale + grow, out.data());
}

Expected<void> ExtractStage::extractResidual(const std::vector<Candidate>& found, std::vector<Candidate>& out,
                                             bool foundModelsOnly) {
  out.clear();
  if (!layerZ_) return layerMaskOut_.empty() ? fail(Errc::kState, "extractResidual before extract") : Expected<void>{};
  layerMaskOut_.copyTo(mask_);
  taken_.clear();
  for (const Candidate& f : found) {
    if (f.modelIndex < 0 || f.modelIndex >= static_cast<int>(models_.size())) continue;
    std::array<cv::Point2f, 4> corners;
    faceCorners(f, 0.0, corners);
    taken_.push_back(corners);
    faceCorners(f, 1.0, corners);  // half a cell more on each side leaves no sliver
    std::array<cv::Point, 4> poly;
    for (int k = 0; k < 4; ++k) poly[k] = cv::Point(cvRound(corners[k].x), cvRound(corners[k].y));
    cv::fillConvexPoly(mask_, poly.data(), 4, cv::Scalar(0));
  }
  open3x3(mask_, morphTmp_);
  enabled_.assign(models_.size(), !foundModelsOnly || found.empty());
  for (const Candidate& f : found)
    if (f.modelIndex >= 0 && f.modelIndex < static_cast<int>(models_.size())) enabled_[f.modelIndex] = true;
  search_.setEnabled(enabled_);
  resolveLayer(out);
  enabled_.assign(models_.size(), true);
  search_.setEnabled(enabled_);
  return {};
}

// Greedy resolution of the layer mask: accept the best non-overlapping hypotheses, remove their
// faces from the mask, search the rest again (whose new boundary now bounds the neighbours).
void ExtractStage::resolveLayer(std::vector<Candidate>& out) {
  double minArea = 1e300;
  for (const auto& m : models_) minArea = std::min(minArea, m.sizeMm[0] * m.sizeMm[1] / (grid_.cellMm * grid_.cellMm));
  if (cv::countNonZero(mask_) < 0.5 * minArea) return;
  for (int pass = 0; pass < params_.passes && static_cast<int>(out.size()) < params_.maxCandidates; ++pass) {
    search_.search(mask_, params_.minBoundary, params_.minScore, hyps_);
    std::sort(hyps_.begin(), hyps_.end(), [](const auto& a, const auto& b) {
      return a.boundary * a.inside > b.boundary * b.inside;
    });
    const size_t firstOfPass = taken_.size();
    for (const extract::Hypothesis& h : hyps_) {
      if (static_cast<int>(out.size()) >= params_.maxCandidates) break;
      const ModelConfig& m = models_[h.model];
      const double w = m.sizeMm[0] / grid_.cellMm * h.scale, hh = m.sizeMm[1] / grid_.cellMm * h.scale;
      std::array<cv::Point2f, 4> corners;
      extract::rectangleCorners(h.c, h.r, h.angleDeg, w, hh, corners.data());
      const double area = rectArea(corners);
      double worst = 0;
      for (const auto& t : taken_) worst = std::max(worst, extract::overlapArea(corners.data(), t.data()));
      bool alternative = false;
      if (worst > kMaxOverlap * area) {
        // Overlaps an accepted face: kept for M2 to decide unless it nearly repeats a face
        // that is already a candidate.
        bool duplicate = false;
        for (const auto& k : out)
          if (k.modelIndex == h.model && angleDiffDeg(k.rz, h.angleDeg, m.symmetryDeg()) < kDuplicateAngleDeg &&
              std::hypot(k.x - grid_.centre(h.c, h.r).x, k.y - grid_.centre(h.c, h.r).y) <
                  kDuplicateShift * std::min(m.sizeMm[0], m.sizeMm[1]))
            duplicate = true;
        if (duplicate) continue;
        alternative = true;
      } else {
        taken_.push_back(corners);
      }
      Candidate cand;
      cand.modelIndex = h.model;
      const cv::Point2d xy = grid_.centre(h.c, h.r);
      cand.x = xy.x;
      cand.y = xy.y;
      cand.rz = wrapAngleDeg(h.angleDeg, m.symmetryDeg());
      cand.score = h.boundary;
      cand.inside = h.inside;
      cand.sizeScale = h.scale;
      cand.layerZ = *layerZ_;
      cand.z = faceHeight(h.c, h.r, h.angleDeg, w * 0.8, hh * 0.8);
      cand.alternative = alternative;
      out.push_back(cand);
    }
    if (taken_.size() == firstOfPass) break;
    for (size_t i = firstOfPass; i < taken_.size(); ++i) {
      std::array<cv::Point, 4> poly;
      for (int k = 0; k < 4; ++k) poly[k] = cv::Point(cvRound(taken_[i][k].x), cvRound(taken_[i][k].y));
      cv::fillConvexPoly(mask_, poly.data(), 4, cv::Scalar(0));
    }
    open3x3(mask_, morphTmp_);
    if (cv::countNonZero(mask_) < 0.5 * minArea) break;
  }
}

double ExtractStage::measureHeight(const Candidate& c) const {
  if (!layerZ_ || c.modelIndex < 0 || c.modelIndex >= static_cast<int>(models_.size())) return c.z;
  const ModelConfig& m = models_[c.modelIndex];
  const cv::Point2d at = grid_.toCell(c.x, c.y);
  return faceHeight(at.x, at.y, c.rz, 0.8 * m.sizeMm[0] / grid_.cellMm, 0.8 * m.sizeMm[1] / grid_.cellMm);
}

// Median of the mean heights of the cells of the inner part of a face (cells with points only).
double ExtractStage::faceHeight(double c, double r, double angleDeg, double w, double h) const {
  const double a = deg2rad(angleDeg), cs = std::cos(a), sn = std::sin(a);
  samples_.clear();
  const int nx = std::max(1, static_cast<int>(w)), ny = std::max(1, static_cast<int>(h));
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double x = (i + 0.5) * w / nx - w / 2, y = (j + 0.5) * h / ny - h / 2;
      const int cc = static_cast<int>(std::lround(c + x * cs - y * sn)), rr = static_cast<int>(std::lround(r + x * sn + y * cs));
      if (cc < 0 || rr < 0 || cc >= meanHeight_.cols || rr >= meanHeight_.rows) continue;
      const float z = meanHeight_.at<float>(rr, cc);
      if (std::isfinite(z) && std::abs(z - *layerZ_) <= params_.layerToleranceMm) samples_.push_back(z);
    }
  if (samples_.empty()) return *layerZ_;
  std::nth_element(samples_.begin(), samples_.begin() + samples_.size() / 2, samples_.end());
  return samples_[samples_.size() / 2];
}

}  // namespace pv
