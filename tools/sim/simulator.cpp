#include "tools/sim/simulator.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>

#include "common/angles.h"
#include "common/files.h"

namespace pv::sim {
namespace fs = std::filesystem;

namespace {

ModelConfig boxModel(const std::string& name, double l, double w, double h) {
  ModelConfig m;
  m.name = name;
  m.type = ModelType::kBox;
  m.sizeMm = cv::Vec3d(l, w, h);
  return m;
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

}  // namespace

struct CellSimulator::State {
  SimulatorOptions options;
  Rig rig;
  std::vector<ModelConfig> models;
  TextureBank bank;
  cv::Mat pattern;
  std::unique_ptr<SceneRenderer> renderer;
};

std::vector<ModelConfig> defaultBoxModels() {
  return {boxModel("box600", 600, 400, 150), boxModel("box400", 400, 300, 200), boxModel("box300", 300, 200, 150)};
}

Expected<std::vector<ModelConfig>> modelsFromNames(const std::vector<std::string>& names) {
  const auto known = defaultBoxModels();
  std::vector<ModelConfig> out;
  for (const std::string& entry : names) {
    const auto colon = entry.find(':');
    const std::string name = entry.substr(0, colon);
    if (name.empty() || name.find_first_of(",\r\n\" ") != std::string::npos)
      return fail(Errc::kInvalidArgument, "model '" + entry + "': the name must be non-empty, without spaces or commas");
    for (const auto& m : out)
      if (m.name == name) return fail(Errc::kInvalidArgument, "model '" + name + "' is listed twice");
    if (colon == std::string::npos) {
      auto it = std::find_if(known.begin(), known.end(), [&](const ModelConfig& m) { return m.name == name; });
      if (it == known.end())
        return fail(Errc::kInvalidArgument,
                    "unknown model '" + name + "' (known: box600, box400, box300, or NAME:LxWxH in mm)");
      out.push_back(*it);
      continue;
    }
    double l = 0, w = 0, h = 0;
    char x1 = 0, x2 = 0;
    std::istringstream in(entry.substr(colon + 1));
    if (!(in >> l >> x1 >> w >> x2 >> h) || x1 != 'x' || x2 != 'x' || !in.eof() || l < 50 || w < 50 || h < 20 ||
        l > 1200 || w > 800 || h > 600)
      return fail(Errc::kInvalidArgument, "model '" + entry +
                                              "': expected NAME:LxWxH in mm with 50 <= L <= 1200, 50 <= W <= 800, "
                                              "20 <= H <= 600");
    out.push_back(boxModel(name, l, w, h));
  }
  return out;
}

std::string sceneDirName(int index, int count) {
  int digits = 4;
  for (int n = count - 1; n >= 10000; n /= 10) ++digits;
  char buf[32];
  std::snprintf(buf, sizeof buf, "scene_%0*d", digits, index);
  return buf;
}

CellSimulator::CellSimulator(std::unique_ptr<State> state) : state_(std::move(state)) {}
CellSimulator::CellSimulator(CellSimulator&&) noexcept = default;
CellSimulator& CellSimulator::operator=(CellSimulator&&) noexcept = default;
CellSimulator::~CellSimulator() = default;

Expected<CellSimulator> CellSimulator::create(SimulatorOptions options) {
  if (options.rig.imageSize.width < 160 || options.rig.imageSize.height < 128 || options.rig.imageSize.width > 8192 ||
      options.rig.imageSize.height > 8192)
    return fail(Errc::kInvalidArgument, "image size must be between 160x128 and 8192x8192");
  if (options.scenes.models.empty()) options.scenes.models = defaultBoxModels();
  for (const auto& m : options.scenes.models)
    if (m.sizeMm[0] > 1220 || m.sizeMm[1] > 820 || std::min(m.sizeMm[0], m.sizeMm[1]) > 820)
      return fail(Errc::kInvalidArgument, "model '" + m.name + "' does not fit on a 1200x800 pallet");
  if (options.scenes.emptyRatio < 0 || options.scenes.emptyRatio > 1)
    return fail(Errc::kInvalidArgument, "empty ratio must be within [0, 1]");
  if (options.scenes.minLayers < 1 || options.scenes.maxLayers < options.scenes.minLayers)
    return fail(Errc::kInvalidArgument, "layers: need 1 <= min <= max");
  auto state = std::make_unique<State>();
  state->options = options;
  state->rig = buildRig(options.rig);
  state->models = options.scenes.models;
  state->bank = TextureBank::create(hash64(options.seed, 0x7e47));
  state->pattern = randomDotPattern(options.rig.patternCells, hash64(options.seed, 0xd075));
  state->renderer = std::make_unique<SceneRenderer>(state->rig, state->bank, state->pattern);
  if (auto ok = state->rig.calibration.validate(); !ok) return fail(Errc::kInternal, "simulated rig: " + ok.error().message);
  return CellSimulator(std::move(state));
}

const SimulatorOptions& CellSimulator::options() const { return state_->options; }
const StereoCalibration& CellSimulator::calibration() const { return state_->rig.calibration; }
const std::vector<ModelConfig>& CellSimulator::models() const { return state_->models; }
const Rig& CellSimulator::rig() const { return state_->rig; }
const cv::Mat& CellSimulator::pattern() const { return state_->pattern; }

RangeParams CellSimulator::rangeParams() const {
  const StereoCalibration& c = state_->rig.calibration;
  double highest = kPalletHeightMm;
  double tallest = 0;
  for (const auto& m : state_->models) tallest = std::max(tallest, m.sizeMm[2]);
  highest += state_->options.scenes.maxLayers * tallest * (1 + state_->options.scenes.sizeVariation);
  const Rig& rig = state_->rig;
  double dMin = 1e300, dMax = -1e300;
  // The rectified focal length depends on the free scaling: alpha 1 (every raw pixel kept,
  // what pipeline/stereo uses) and OpenCV's default -1 differ by 30 % for converging
  // cameras; cover both.
  for (double alpha : {-1.0, 1.0}) {
    cv::Mat R1, R2, P1, P2, Q;
    cv::stereoRectify(cv::Mat(c.K1), c.D1, cv::Mat(c.K2), c.D2, c.imageSize, cv::Mat(c.R), cv::Mat(c.T), R1, R2, P1,
                      P2, Q, cv::CALIB_ZERO_DISPARITY, alpha, c.imageSize);
    const double fb = -P2.at<double>(0, 3), offset = P1.at<double>(0, 2) - P2.at<double>(0, 2);
    const cv::Matx33d r1(R1);
    for (int v = 0; v < c.imageSize.height; v += 32)
      for (int u = 0; u < c.imageSize.width; u += 32) {
        const cv::Vec3d d = rig.left.rayThrough(u, v);
        for (double z : {0.0, highest}) {
          const double t = (z - rig.left.centre[2]) / d[2];
          const cv::Vec3d pc = r1 * rig.left.toCamera(rig.left.centre + d * t);
          const double disp = fb / pc[2] + offset;
          dMin = std::min(dMin, disp);
          dMax = std::max(dMax, disp);
        }
      }
  }
  RangeParams p;
  const double scale = static_cast<double>(p.width) / c.imageSize.width;
  p.minDisparity = static_cast<int>(std::floor(dMin * scale * 0.9));
  const int span = static_cast<int>(std::ceil(dMax * scale * 1.1)) - p.minDisparity;
  p.numDisparities = std::max(16, (span + 15) / 16 * 16);
  return p;
}

std::string CellSimulator::cellYaml(const std::string& calibrationFile) const {
  const RangeParams r = rangeParams();
  std::string s = "# Simulated depalletizing cell, written by pickvision simulate (seed " +
                  std::to_string(state_->options.seed) + ").\n";
  s += "calibration: " + calibrationFile + "\n";
  s += "models:\n";
  for (const auto& m : state_->models) {
    s += "  - name: " + m.name + "\n    type: box\n";
    s += "    size_mm: [" + num(m.sizeMm[0]) + ", " + num(m.sizeMm[1]) + ", " + num(m.sizeMm[2]) + "]\n";
  }
  double lowest = 1e300;
  for (const auto& m : state_->models) lowest = std::min(lowest, m.sizeMm[2]);
  s += "# Below half the lowest box on the pallet deck there is no layer: an empty pallet.\n";
  s += "extract:\n  min_layer_z_mm: " + num(kPalletHeightMm + 0.5 * lowest) + "\n";
  s += "# Floor to the highest possible stack, at the default range width.\n";
  s += "range:\n  width: " + std::to_string(r.width) + "\n";
  s += "  min_disparity: " + std::to_string(r.minDisparity) + "\n";
  s += "  num_disparities: " + std::to_string(r.numDisparities) + "\n";
  return s;
}

SimScene CellSimulator::scene(int index) const {
  return generateScene(state_->options.scenes, state_->bank,
                       hash64(state_->options.seed, static_cast<std::uint64_t>(index) + 1));
}

SimScene CellSimulator::planeScene(double heightMm) const {
  SimScene s;
  SimBox b;
  b.solid.centre = {0, 0};
  b.solid.size = cv::Vec3d(20000, 20000, 10);
  b.solid.z0 = heightMm - 10;
  b.material = Material::kCardboard;
  b.albedo = 0.6f;
  s.boxes.push_back(b);
  s.lighting.grayGain = 140 / 0.6;
  s.lighting.onAmbientGain = 0.45 * s.lighting.grayGain;
  s.lighting.projectorGain = 85 / 0.6;
  s.noiseSeed = hash64(state_->options.seed, static_cast<std::uint64_t>(std::llround(heightMm * 1000)));
  return s;
}

std::vector<TruthObject> CellSimulator::truth(const SimScene& scene) const {
  int top = -1;
  for (const SimBox& b : scene.boxes)
    if (!b.model.empty()) top = std::max(top, b.layer);
  std::vector<TruthObject> out;
  const Rig& rig = state_->rig;
  constexpr double kMargin = 2.0;  // px: the whole edge, blur included, is in the image
  for (const SimBox& b : scene.boxes) {
    if (b.model.empty() || b.layer != top) continue;
    const PreparedBox p(b.solid);
    bool inside = true;
    for (int k = 0; k < 8 && inside; ++k) {
      // Corners and edge midpoints of the top face.
      const double sx[8] = {-1, 1, 1, -1, 0, 1, 0, -1}, sy[8] = {-1, -1, 1, 1, -1, 0, 1, 0};
      const double lx = sx[k] * p.hx, ly = sy[k] * p.hy;
      const cv::Vec3d q(p.cx + p.c * lx - p.s * ly, p.cy + p.s * lx + p.c * ly, p.z1);
      for (const CameraModel* cam : {&rig.left, &rig.right}) {
        bool front = false;
        const cv::Point2d uv = cam->project(q, &front);
        if (!front || uv.x < kMargin || uv.y < kMargin || uv.x > cam->size.width - 1 - kMargin ||
            uv.y > cam->size.height - 1 - kMargin)
          inside = false;
      }
    }
    if (!inside) continue;
    out.push_back(TruthObject{b.model, b.solid.centre.x, b.solid.centre.y, b.solid.top(),
                              wrapAngleDeg(rad2deg(b.solid.angleRad), b.symmetryDeg)});
  }
  return out;
}

cv::Mat CellSimulator::surfacePoints(const SimScene& scene) const { return state_->renderer->surfacePoints(scene); }

SceneBundle CellSimulator::render(int index) const { return render(scene(index), index); }

SceneBundle CellSimulator::render(const SimScene& scene, int index) const {
  const StereoImages images = state_->renderer->render(scene, state_->options.render);
  SceneBundle b;
  b.left = images.left;
  b.right = images.right;
  b.gray = images.gray;
  b.truth = truth(scene);
  int load = 0;
  for (const SimBox& box : scene.boxes) load += box.model.empty() ? 0 : 1;
  const Lighting& l = scene.lighting;
  // Fixed, index-derived timestamps keep the files reproducible.
  const std::int64_t t0 = 1'700'000'000'000'000LL + static_cast<std::int64_t>(index) * 10'000'000LL;
  b.meta = nlohmann::json{
      {"simulated", true},
      {"seed", state_->options.seed},
      {"index", index},
      {"model", scene.model},
      {"layers", scene.layers},
      {"boxes", load},
      {"pickable", b.truth->size()},
      {"camera_ids", {{"left", "sim-left"}, {"right", "sim-right"}}},
      {"projector", {{"left", "on"}, {"right", "on"}, {"gray", "off"}}},
      {"timestamps_us", {{"left", t0}, {"right", t0}, {"gray", t0 + 60'000}}},
      // The projector-on pair is exposed shorter than the gray image (the room light's share).
      {"exposure_us",
       {{"left", std::round(20000 * l.onAmbientGain / l.grayGain)},
        {"right", std::round(20000 * l.onAmbientGain / l.grayGain)},
        {"gray", 20000}}},
      {"lighting",
       {{"gray_gain", l.grayGain}, {"on_ambient_gain", l.onAmbientGain}, {"projector_gain", l.projectorGain},
        {"right_gain", l.rightGain}, {"black", l.black}}},
  };
  return b;
}

Expected<void> CellSimulator::writeDataset(const fs::path& dir, int count,
                                           const std::function<void(int done)>& progress) const {
  if (count < 0) return fail(Errc::kInvalidArgument, "scene count must not be negative");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return fail(Errc::kIo, "cannot create " + dir.string() + ": " + ec.message());
  for (int i = 0; i < count; ++i)
    if (fs::exists(dir / sceneDirName(i, count), ec))
      return fail(Errc::kIo, (dir / sceneDirName(i, count)).string() + " already exists; choose an empty --out directory");
  if (auto ok = saveCalibration(dir / "stereo.yaml", calibration()); !ok) return ok;
  if (auto ok = writeFileAtomic(dir / "cell.yaml", cellYaml()); !ok) return ok;
  // Scenes are independent: render a few at once (the renderer's own parallel loops then run
  // serially inside each), which also overlaps the PNG encoding.
  const int workers = std::max(1, std::min(cv::getNumThreads(), 4));
  std::atomic<int> next{0}, done{0};
  std::vector<Error> errors(static_cast<size_t>(workers));
  std::vector<char> failed(static_cast<size_t>(workers), 0);
  cv::parallel_for_(cv::Range(0, workers), [&](const cv::Range& r) {
    for (int w = r.start; w < r.end; ++w) {
      for (int i = next++; i < count; i = next++) {
        if (failed[static_cast<size_t>(w)]) break;
        auto ok = saveSceneBundle(dir / sceneDirName(i, count), render(i));
        if (!ok) {
          errors[static_cast<size_t>(w)] = ok.error();
          failed[static_cast<size_t>(w)] = 1;
          next = count;
          break;
        }
        const int n = ++done;
        if (progress) progress(n);
      }
    }
  }, workers);
  for (int w = 0; w < workers; ++w)
    if (failed[static_cast<size_t>(w)]) return std::unexpected(errors[static_cast<size_t>(w)]);
  return {};
}

}  // namespace pv::sim
