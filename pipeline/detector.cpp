#include "pipeline/detector.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "common/angles.h"

namespace pv {
namespace {

constexpr double kSameCandidateMm = 10, kSameCandidateDeg = 2;
constexpr double kNeighbourGapMm = 4;     // typical gap between boxes of a layer
constexpr double kNeighbourInside = 0.9;  // share of a proposed face that must be top layer
constexpr double kRepeatShare = 0.3;      // a proposal this close to a known face (share of its width),
constexpr double kTriedRadiusMm = 10;     // or this close to a tried candidate or a found face below
                                          // position.min_score,
constexpr double kRepeatDeg = 20;         // and this similar in angle repeats it
constexpr double kProposalOverlap = 0.6;  // share of a proposal that may overlap found faces ...
constexpr double kSolidScore = 0.95;      // ... of at least this positioning score
// A face that lost to a face offset from it by half a box: they overlap by more than
// kClashShare of the face, their angles differ by kOffsetParallelDeg at most, and the offset
// lies along one of its axes, between kHalfOffsetMin and kHalfOffsetMax of its size there
// and within kOffsetAcross of its size across.
constexpr double kClashShare = 0.2;
constexpr double kOffsetParallelDeg = 3;
constexpr double kHalfOffsetMin = 0.3, kHalfOffsetMax = 0.7, kOffsetAcross = 0.15;

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

bool Detector::repeats(const Candidate& c, const std::vector<Candidate>& faces, double radiusMm, double deg,
                       double minScore) const {
  const ModelConfig& m = models_[c.modelIndex];
  for (const Candidate& f : faces)
    if (f.modelIndex == c.modelIndex && f.score >= minScore && std::hypot(f.x - c.x, f.y - c.y) < radiusMm &&
        angleDiffDeg(f.rz, c.rz, m.symmetryDeg()) < deg)
      return true;
  return false;
}

// Whether a proposed face overlaps a confirmed one (found_) of a high score by more than
// kProposalOverlap. A face of a lower score may itself be false (its sides on the seams of
// two boxes), and the proposals across it are what replaces it. So may one of a high score
// that is offset by half a box: each of the two true faces it covers overlaps it by half, and
// they must still be proposed for the positioning to put them in its place (keepBest).
bool Detector::overlapsFound(const Candidate& c) const {
  const ModelConfig& m = models_[c.modelIndex];
  for (const Candidate& f : found_)
    if (f.score >= kSolidScore && overlapMm2(c, f) > kProposalOverlap * m.sizeMm[0] * m.sizeMm[1]) return true;
  return false;
}

// The area two faces (their models' top faces at their poses) have in common, mm².
double Detector::overlapMm2(const Candidate& c, const Candidate& f) const {
  const ModelConfig& m = models_[c.modelIndex];
  const ModelConfig& mf = models_[f.modelIndex];
  cv::Point2f a[4], b[4];
  extract::rectangleCorners(c.x, c.y, c.rz, m.sizeMm[0], m.sizeMm[1], a);
  extract::rectangleCorners(f.x, f.y, f.rz, mf.sizeMm[0], mf.sizeMm[1], b);
  return extract::overlapArea(a, b);
}

// The face of a detection: the grasp offset taken off again.
Candidate Detector::faceOf(const Detection& d) const {
  const ModelConfig& m = models_[d.modelIndex];
  Candidate c;
  c.modelIndex = d.modelIndex;
  c.rz = d.rz - m.graspRzDeg;
  const double t = deg2rad(c.rz), cs = std::cos(t), sn = std::sin(t);
  const cv::Vec3d& g = m.graspOffsetMm;
  c.x = d.x - (g[0] * cs - g[1] * sn);
  c.y = d.y - (g[0] * sn + g[1] * cs);
  c.z = d.z - g[2];
  c.layerZ = c.z;
  c.score = d.score;
  return c;
}

Detector::Detector(RangeStage range, ExtractStage extract, PositionStage position, std::vector<ModelConfig> models,
                   bool oneModelPerLayer, double minScore, std::vector<int> cellIndex)
    : range_(std::move(range)),
      extract_(extract),
      layerStage_(std::move(extract)),
      position_(std::move(position)),
      models_(std::move(models)),
      oneModelPerLayer_(oneModelPerLayer),
      minScore_(minScore),
      cellIndex_(std::move(cellIndex)) {}

Expected<std::unique_ptr<Detector>> Detector::create(const CellConfig& cell, const StereoCalibration& calib,
                                                     const JobConfig& job) {
  std::vector<ModelConfig> models;
  std::vector<int> index;
  for (size_t i = 0; i < cell.models.size(); ++i) {
    const auto& m = cell.models[i];
    if (job.models.empty() || std::find(job.models.begin(), job.models.end(), m.name) != job.models.end()) {
      models.push_back(m);
      index.push_back(static_cast<int>(i));
    }
  }
  auto range = RangeStage::create(calib, cell.range);
  if (!range) return std::unexpected(range.error());
  auto extract = ExtractStage::create(calib, models, cell.extract);
  if (!extract) return std::unexpected(extract.error());
  auto position = PositionStage::create(calib, models, cell.position);
  if (!position) return std::unexpected(position.error());
  return std::unique_ptr<Detector>(
      new Detector(std::move(*range), std::move(*extract), std::move(*position), std::move(models),
                   cell.position.oneModelPerLayer, cell.position.minScore, std::move(index)));
}

Expected<SceneResult> Detector::detect(const cv::Mat& left, const cv::Mat& right, const cv::Mat& gray) {
  SceneResult result;
  const auto t0 = std::chrono::steady_clock::now();
  if (auto ok = range_.compute(left, right, rangeImage_); !ok) return std::unexpected(ok.error());
  result.timing.rangeMs = msSince(t0);
  if (auto ok = recognize(rangeImage_, left, right, gray, result); !ok) return std::unexpected(ok.error());
  result.timing.totalMs = msSince(t0);
  return result;
}

Expected<void> Detector::recognize(const RangeImage& range, const cv::Mat& left, const cv::Mat& right,
                                   const cv::Mat& gray, SceneResult& result) {
  if (auto ok = position_.setDotPair(left, right); !ok) return ok;
  const auto t = std::chrono::steady_clock::now();
  if (auto ok = extract_.extract(range, candidates_); !ok) return ok;
  result.timing.extractMs = msSince(t);
  return positionRounds(extract_, gray, result);
}

Expected<void> Detector::extractCandidates(const RangeImage& range, std::vector<Candidate>& first) {
  return extract_.extract(range, first);
}

Expected<void> Detector::positionCandidates(const RangeImage& range, const cv::Mat& left, const cv::Mat& right,
                                            const cv::Mat& gray, const std::vector<Candidate>& first,
                                            SceneResult& result) {
  candidates_.assign(first.begin(), first.end());
  if (auto ok = position_.setDotPair(left, right); !ok) return ok;
  const auto t = std::chrono::steady_clock::now();
  if (auto ok = layerStage_.extractLayer(range); !ok) return ok;
  result.timing.extractMs = msSince(t);
  return positionRounds(layerStage_, gray, result);
}

Expected<void> Detector::positionRounds(ExtractStage& extract, const cv::Mat& gray, SceneResult& result) {
  result.objects.clear();
  result.candidates = static_cast<int>(candidates_.size());
  auto t = std::chrono::steady_clock::now();
  if (auto ok = position_.position(gray, candidates_, result.objects); !ok) return ok;
  if (result.objects.empty() && !candidates_.empty()) {
    // A layer where no candidate made a face may have every candidate further off its box
    // than the search window reaches: a layer of four boxes that covers the pallet, each with
    // two sides on the blob's boundary and nothing else to place its silhouette by, where the
    // range image reaches beyond the boxes at the rows' ends (the candidates lay 38-49 mm
    // off). Nothing found leaves no neighbour to propose them from: the candidates are
    // searched again over a window kWideSearchScale times as wide.
    position_.setSearchScale(kWideSearchScale);
    auto ok = position_.position(gray, candidates_, result.objects);
    position_.setSearchScale(1);
    if (!ok) return ok;
  }
  result.timing.positionMs = msSince(t);
  tried_ = candidates_;
  for (int round = 0; round < kResidualRounds && !result.objects.empty(); ++round) {
    found_.clear();
    for (const Detection& d : result.objects) found_.push_back(faceOf(d));
    t = std::chrono::steady_clock::now();
    if (auto ok = extract.extractResidual(found_, candidates_, oneModelPerLayer_); !ok) return ok;
    result.timing.extractMs += msSince(t);
    // A candidate that repeats one already positioned in this scene would give the same answer.
    std::erase_if(candidates_,
                  [&](const Candidate& c) { return repeats(c, tried_, kSameCandidateMm, kSameCandidateDeg); });
    if (candidates_.empty()) break;
    tried_.insert(tried_.end(), candidates_.begin(), candidates_.end());
    result.candidates += static_cast<int>(candidates_.size());
    const size_t before = result.objects.size();
    t = std::chrono::steady_clock::now();
    if (auto ok = position_.positionMore(gray, candidates_, result.objects); !ok) return ok;
    result.timing.positionMs += msSince(t);
    if (result.objects.size() <= before) break;
  }
  if (auto ok = growFromNeighbours(extract, gray, result); !ok) return ok;
  for (Detection& d : result.objects) d.modelIndex = cellIndex_[d.modelIndex];
  return {};
}

// Proposes the faces that would lie next to each confirmed one (on each side, in both
// orientations, flush with either end or centred) where the layer mask has room for them, and
// the face beyond each face that lost to one offset from it by half a box (below).
void Detector::proposeNeighbours(const ExtractStage& extract, const std::vector<Detection>& objects,
                                 const std::vector<Detection>& displaced, std::vector<Candidate>& out) {
  out.clear();
  const extract::GridSpec& grid = extract.grid();
  const cv::Mat& mask = extract.layerMask();
  if (mask.empty()) return;
  found_.clear();
  for (const Detection& d : objects) found_.push_back(faceOf(d));
  auto propose = [&](Candidate n) {
    const ModelConfig& m = models_[n.modelIndex];
    const cv::Point2d at = grid.toCell(n.x, n.y);
    if (extract::insideFraction(mask, at.x, at.y, n.rz, m.sizeMm[0] / grid.cellMm, m.sizeMm[1] / grid.cellMm) <
        kNeighbourInside)
      return;
    // A candidate tried before settles a proposal only if the proposal lies well inside its
    // search window; a found face or another proposal settles a wider circle. A found face
    // below min_score (one taken at the lower score of a box alone, at a pallet's edge or
    // beside something brighter) settles only as a candidate does: its candidate may have lain
    // further off its box than the search window reaches, so that the search settled on print
    // and a gap's far flank beside it, and the proposal from its neighbour may start at the box.
    // (From 0.7 down, a proposal 6 mm off a true face of 0.66 scored 0.68 and replaced it.)
    const double wide = kRepeatShare * std::min(m.sizeMm[0], m.sizeMm[1]);
    if (repeats(n, found_, wide, kRepeatDeg, minScore_) || repeats(n, found_, kTriedRadiusMm, kRepeatDeg) ||
        repeats(n, out, wide, kRepeatDeg) || repeats(n, tried_, kTriedRadiusMm, kRepeatDeg) || overlapsFound(n))
      return;
    n.z = extract.measureHeight(n);  // its own height, not its neighbour's
    out.push_back(n);
  };
  for (const Candidate& f : found_) {
    const ModelConfig& m = models_[f.modelIndex];
    const double a = m.sizeMm[0] / 2, b = m.sizeMm[1] / 2;
    const double t = deg2rad(f.rz), c = std::cos(t), s = std::sin(t);
    for (int turn = 0; turn < 2; ++turn) {
      const double p = turn ? b : a, q = turn ? a : b;  // neighbour's half sizes along the face's x, y
      for (int side = 0; side < 4; ++side) {
        const bool alongX = side % 2 == 0;
        const double sign = side < 2 ? 1.0 : -1.0;
        const double reach = alongX ? a + kNeighbourGapMm + p : b + kNeighbourGapMm + q;
        // Room to slide along the side (either sign: the neighbour may be the longer one).
        const double slack = std::abs(alongX ? b - q : a - p);
        const int slides = slack > 1 ? 3 : 1;  // flush with either end and centred, or centred
        for (int k = 0; k < slides; ++k) {
          const double slide = slides == 1 ? 0.0 : (k - 1) * slack;
          const double lx = alongX ? sign * reach : slide, ly = alongX ? slide : sign * reach;
          Candidate n = f;
          n.x = f.x + lx * c - ly * s;
          n.y = f.y + lx * s + ly * c;
          n.rz = wrapAngleDeg(f.rz + (turn ? 90.0 : 0.0), m.symmetryDeg());
          propose(n);
        }
      }
    }
  }
  // A face offset by half a box from two true faces has its sides on their flap seams and
  // the gap between them on its centre line, and may score higher than either. When the
  // extraction put the far one's candidate off (the end of a row, where the range image
  // reaches beyond the boxes), nothing proposes it: the near one lost to the offset face, and
  // the offset face's neighbour there lies beyond the layer. The face beyond the one that lost,
  // on the offset face's side, is that far box; with it the two replace the offset face
  // (PositionStage::keepBest). Only for a face that lost to one face alone, of its model and
  // angle, offset from it along one axis by about half the face.
  for (const Detection& dd : displaced) {
    const Candidate d = faceOf(dd);
    const ModelConfig& m = models_[d.modelIndex];
    const Candidate* winner = nullptr;
    int clashing = 0;
    for (const Candidate& f : found_) {
      const ModelConfig& mf = models_[f.modelIndex];
      if (overlapMm2(d, f) > kClashShare * std::min(m.sizeMm[0] * m.sizeMm[1], mf.sizeMm[0] * mf.sizeMm[1])) {
        ++clashing;
        winner = &f;
      }
    }
    if (clashing != 1 || winner->modelIndex != d.modelIndex ||
        angleDiffDeg(winner->rz, d.rz, m.symmetryDeg()) > kOffsetParallelDeg)
      continue;
    const double t = deg2rad(d.rz), c = std::cos(t), s = std::sin(t);
    const double u = (winner->x - d.x) * c + (winner->y - d.y) * s;   // along d's x
    const double v = -(winner->x - d.x) * s + (winner->y - d.y) * c;  // along d's y
    for (int axis = 0; axis < 2; ++axis) {
      const double along = axis == 0 ? u : v, across = axis == 0 ? v : u;
      const double size = m.sizeMm[axis], other = m.sizeMm[1 - axis];
      if (std::abs(along) < kHalfOffsetMin * size || std::abs(along) > kHalfOffsetMax * size ||
          std::abs(across) > kOffsetAcross * other)
        continue;
      const double reach = std::copysign(size + kNeighbourGapMm, along);
      Candidate n = d;
      n.x = d.x + (axis == 0 ? reach * c : -reach * s);
      n.y = d.y + (axis == 0 ? reach * s : reach * c);
      propose(n);
    }
  }
}

Expected<void> Detector::growFromNeighbours(const ExtractStage& extract, const cv::Mat& gray, SceneResult& result) {
  for (int round = 0; round < kGrowRounds && !result.objects.empty(); ++round) {
    proposeNeighbours(extract, result.objects, position_.displaced(), candidates_);
    if (candidates_.empty()) break;
    tried_.insert(tried_.end(), candidates_.begin(), candidates_.end());
    result.candidates += static_cast<int>(candidates_.size());
    const auto t = std::chrono::steady_clock::now();
    if (auto ok = position_.positionMore(gray, candidates_, result.objects); !ok) return ok;
    result.timing.positionMs += msSince(t);
  }
  return {};
}

Expected<LoadedCell> loadDetector(const std::filesystem::path& configFile) {
  LoadedCell out;
  auto cell = loadCellConfig(configFile);
  if (!cell) return std::unexpected(cell.error());
  out.cell = std::move(*cell);
  auto calib = loadCalibration(out.cell.calibrationPath);
  if (!calib) return std::unexpected(calib.error());
  out.calib = *calib;
  auto det = Detector::create(out.cell, out.calib, out.cell.jobs.front());
  if (!det) return std::unexpected(det.error());
  out.detector = std::move(*det);
  return out;
}

}  // namespace pv
