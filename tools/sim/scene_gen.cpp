#include "tools/sim/scene_gen.h"

#include <algorithm>
#include <cmath>

#include "common/angles.h"

namespace pv::sim {
namespace {

constexpr double kPalletLength = 1200, kPalletWidth = 800;

SimBox woodPart(cv::Point2d local, cv::Vec3d size, double z0, cv::Point2d centre, double angle, float albedo,
                Rng& rng) {
  const double c = std::cos(angle), s = std::sin(angle);
  SimBox b;
  b.solid.centre = {centre.x + c * local.x - s * local.y, centre.y + s * local.x + c * local.y};
  b.solid.angleRad = angle;
  b.solid.size = size;
  b.solid.z0 = z0;
  b.material = Material::kWood;
  b.albedo = albedo * static_cast<float>(rng.uniform(0.93, 1.07));
  b.noiseOffset = cv::Point2f(static_cast<float>(rng.uniform(0, 2048)), static_cast<float>(rng.uniform(0, 256)));
  return b;
}

// One way to fill a layer: bands of boxes side by side along u, stacked along v. Band type 0
// holds boxes with their length along u, type 1 boxes turned by 90 degrees. `transposed`
// maps u to the pallet's y axis instead of its x axis.
struct LayerDesign {
  std::vector<int> bands;
  bool transposed = false;
  int count = 0;
};

std::vector<LayerDesign> layerDesigns(double len, double wid) {
  std::vector<LayerDesign> all;
  for (bool transposed : {false, true}) {
    const double du = transposed ? kPalletWidth : kPalletLength, dv = transposed ? kPalletLength : kPalletWidth;
    const double tol = 0.015 * du;
    const int n0 = static_cast<int>((du + tol) / len), n1 = static_cast<int>((du + tol) / wid);
    for (int a = 0; a <= 12; ++a)
      for (int b = 0; b <= 12; ++b) {
        if (a + b == 0 || (a > 0 && n0 == 0) || (b > 0 && n1 == 0)) continue;
        if (a * wid + b * len > dv + tol) continue;
        LayerDesign d;
        d.transposed = transposed;
        d.bands.assign(a, 0);
        d.bands.insert(d.bands.end(), b, 1);
        d.count = a * n0 + b * n1;
        all.push_back(d);
      }
  }
  int best = 0;
  for (const auto& d : all) best = std::max(best, d.count);
  std::vector<LayerDesign> good;
  for (const auto& d : all)
    if (d.count >= (best >= 6 ? best - 1 : best)) good.push_back(d);
  return good;
}

struct Placed {
  double u, v, phiDeg;  // centre and length-axis angle in the (u, v) frame
  cv::Vec3d size;
};

std::vector<Placed> layLayer(const LayerDesign& design, const ModelConfig& model, bool mirrored,
                             const SceneOptions& o, Rng& rng) {
  std::vector<int> bands = design.bands;
  if (mirrored) std::reverse(bands.begin(), bands.end());
  const double du = design.transposed ? kPalletWidth : kPalletLength;
  const double tol = 0.015 * du;
  auto gap = [&] { return rng.chance(o.touchChance) ? 0.0 : rng.uniform(0, o.maxGapMm); };
  std::vector<Placed> out;
  std::vector<std::pair<size_t, size_t>> bandRange;
  std::vector<double> bandHeight;
  for (int type : bands) {
    const double along = type == 0 ? model.sizeMm[0] : model.sizeMm[1];
    const int n = static_cast<int>((du + tol) / along);
    const size_t first = out.size();
    double cursor = 0, height = 0;
    for (int k = 0; k < n; ++k) {
      Placed p;
      for (int i = 0; i < 3; ++i) p.size[i] = model.sizeMm[i] * (1 + rng.uniform(-o.sizeVariation, o.sizeVariation));
      const double jitter = rng.chance(0.5) ? rng.uniform(-0.4, 0.4) : rng.uniform(-o.maxRotationDeg, o.maxRotationDeg);
      const double j = deg2rad(jitter);
      const double eu0 = type == 0 ? p.size[0] : p.size[1], ev0 = type == 0 ? p.size[1] : p.size[0];
      const double eu = eu0 * std::abs(std::cos(j)) + ev0 * std::abs(std::sin(j));
      const double ev = eu0 * std::abs(std::sin(j)) + ev0 * std::abs(std::cos(j));
      if (k > 0) cursor += gap();
      p.u = cursor + eu / 2;
      p.v = ev;  // extent for now; the centre is set once the band height is known
      p.phiDeg = (type == 0 ? 0.0 : 90.0) + jitter;
      cursor += eu;
      height = std::max(height, ev);
      out.push_back(p);
    }
    const double shift = -cursor / 2 + rng.uniform(-4, 4);
    for (size_t i = first; i < out.size(); ++i) out[i].u += shift;
    bandRange.emplace_back(first, out.size());
    bandHeight.push_back(height);
  }
  double total = 0;
  std::vector<double> bandCentre;
  for (size_t b = 0; b < bands.size(); ++b) {
    if (b > 0) total += gap();
    bandCentre.push_back(total + bandHeight[b] / 2);
    total += bandHeight[b];
  }
  const double vShift = -total / 2 + rng.uniform(-4, 4);
  for (size_t b = 0; b < bands.size(); ++b)
    for (size_t i = bandRange[b].first; i < bandRange[b].second; ++i) {
      const double slack = std::min(2.0, (bandHeight[b] - out[i].v) / 2);
      out[i].v = bandCentre[b] + vShift + rng.uniform(-slack, slack);
    }
  return out;
}

Lighting randomLighting(const SceneOptions& o, float boxAlbedo, Rng& rng) {
  Lighting l;
  if (!o.lightingVariation) {
    l.grayGain = 140.0 / boxAlbedo;
    l.onAmbientGain = 0.45 * l.grayGain;
    l.projectorGain = 85.0 / boxAlbedo;
    return l;
  }
  l.grayGain = rng.uniform(105, 175) / boxAlbedo;
  l.onAmbientGain = l.grayGain * rng.uniform(0.3, 0.6);
  l.projectorGain = rng.uniform(65, 110) / boxAlbedo;
  l.rightGain = rng.uniform(0.94, 1.06);
  l.black = rng.uniform(2, 8);
  l.gradX = rng.uniform(-0.15, 0.15);
  l.gradY = rng.uniform(-0.15, 0.15);
  l.noiseRead = rng.uniform(0.8, 1.6);
  l.noiseShot = rng.uniform(0.03, 0.08);
  return l;
}

}  // namespace

bool footprintsOverlap(const SolidBox& a, const SolidBox& b, double shrink) {
  const SolidBox* boxes[2] = {&a, &b};
  for (const SolidBox* axisBox : boxes)
    for (int k = 0; k < 2; ++k) {
      const double ang = axisBox->angleRad + k * kPi / 2;
      const cv::Point2d ax(std::cos(ang), std::sin(ang));
      double lo[2], hi[2];
      for (int i = 0; i < 2; ++i) {
        const SolidBox& s = *boxes[i];
        const double c = std::cos(s.angleRad), sn = std::sin(s.angleRad);
        const double hx = s.size[0] / 2 - shrink, hy = s.size[1] / 2 - shrink;
        const double centre = s.centre.x * ax.x + s.centre.y * ax.y;
        const double r = hx * std::abs(c * ax.x + sn * ax.y) + hy * std::abs(-sn * ax.x + c * ax.y);
        lo[i] = centre - r;
        hi[i] = centre + r;
      }
      if (hi[0] < lo[1] || hi[1] < lo[0]) return false;
    }
  return true;
}

std::vector<SimBox> eurPallet(cv::Point2d centre, double angle, Rng& rng) {
  std::vector<SimBox> parts;
  const float wood = static_cast<float>(rng.uniform(0.38, 0.6));
  const double deckY[5] = {-327.5, -163.75, 0, 163.75, 327.5}, deckW[5] = {145, 100, 145, 100, 145};
  for (int i = 0; i < 5; ++i)
    parts.push_back(woodPart({0, deckY[i]}, {kPalletLength, deckW[i], 22}, 122, centre, angle, wood, rng));
  for (double x : {-527.5, 0.0, 527.5}) {
    parts.push_back(woodPart({x, 0}, {145, kPalletWidth, 22}, 100, centre, angle, wood, rng));
    for (double y : {-350.0, 0.0, 350.0})
      parts.push_back(woodPart({x, y}, {145, y == 0 ? 145.0 : 100.0, 78}, 22, centre, angle, wood * 0.9f, rng));
  }
  for (double y : {-350.0, 0.0, 350.0})
    parts.push_back(woodPart({0, y}, {kPalletLength, y == 0 ? 145.0 : 100.0, 22}, 0, centre, angle, wood, rng));
  return parts;
}

namespace {

// What all boxes of one load share.
struct LoadStyle {
  float albedo;
  float bevel, bevelWidth;
  PrintStyle print;
  cv::Point2d palletCentre;
  double palletAngle;
};

// Adds one layer of boxes in `design` (mirrored on odd layers) to `scene`; boxes rest on the
// highest box of the previous layer below them (from index prevStart on), or on the deck.
void addLayer(SimScene& scene, const LayerDesign& design, const ModelConfig& model, int layer, size_t prevStart,
              const LoadStyle& style, const SceneOptions& o, const TextureBank& bank, Rng& rng) {
  auto placed = layLayer(design, model, layer % 2 == 1, o, rng);
  const cv::Point2d shift(rng.uniform(-6, 6), rng.uniform(-6, 6));
  if (layer == scene.layers - 1 && !rng.chance(o.fullTopLayerChance) && placed.size() > 1) {
    const int keep = rng.uniformInt(1, static_cast<int>(placed.size()) - 1);
    for (size_t i = placed.size() - 1; i > 0; --i)
      std::swap(placed[i], placed[static_cast<size_t>(rng.uniformInt(0, static_cast<int>(i)))]);
    placed.resize(static_cast<size_t>(keep));
  }
  const size_t layerStart = scene.boxes.size();
  const double c = std::cos(style.palletAngle), s = std::sin(style.palletAngle);
  for (const Placed& p : placed) {
    const double px = (design.transposed ? p.v : p.u) + shift.x, py = (design.transposed ? p.u : p.v) + shift.y;
    const double phi = design.transposed ? 90.0 - p.phiDeg : p.phiDeg;
    SimBox b;
    b.solid.centre = {style.palletCentre.x + c * px - s * py, style.palletCentre.y + s * px + c * py};
    b.solid.angleRad = style.palletAngle + deg2rad(phi);
    b.solid.size = p.size;
    b.material = Material::kCardboard;
    b.albedo = style.albedo * static_cast<float>(rng.uniform(0.97, 1.03));
    b.bevel = style.bevel;
    b.bevelWidthMm = style.bevelWidth;
    b.noiseOffset = cv::Point2f(static_cast<float>(rng.uniform(0, 1024)), static_cast<float>(rng.uniform(0, 1024)));
    b.layer = layer;
    b.model = model.name;
    b.symmetryDeg = model.symmetryDeg();
    double z0 = kPalletHeightMm;
    if (layer > 0) {
      z0 = 0;
      for (size_t k = prevStart; k < layerStart; ++k)
        if (footprintsOverlap(b.solid, scene.boxes[k].solid, 1.0)) z0 = std::max(z0, scene.boxes[k].solid.top());
      if (z0 == 0)  // overhanging entirely (cannot happen with the band patterns)
        for (size_t k = prevStart; k < layerStart; ++k) z0 = std::max(z0, scene.boxes[k].solid.top());
    }
    b.solid.z0 = z0;
    // Only the two highest layers can show their tops; the others stay plain.
    if (o.decorations && layer >= scene.layers - 2) {
      Rng paintRng = rng.fork(scene.boxes.size());
      b.topTexture = static_cast<int>(scene.textures.size());
      scene.textures.push_back(paintTopFace(b, style.print, bank, paintRng));
    }
    scene.boxes.push_back(std::move(b));
  }
}

}  // namespace

SimScene generateScene(const SceneOptions& o, const TextureBank& bank, std::uint64_t seed) {
  Rng rng(seed);
  SimScene scene;
  scene.noiseSeed = rng.next();
  LoadStyle style;
  style.palletCentre = cv::Point2d(rng.uniform(-15, 15), rng.uniform(-15, 15));
  style.palletAngle = deg2rad(rng.uniform(-1.5, 1.5));
  Rng palletRng = rng.fork(1);
  scene.boxes = eurPallet(style.palletCentre, style.palletAngle, palletRng);
  scene.floorAlbedo = static_cast<float>(rng.uniform(0.28, 0.45));
  const bool empty = o.models.empty() || rng.chance(o.emptyRatio);
  const int modelIndex = o.models.empty() ? -1 : rng.uniformInt(0, static_cast<int>(o.models.size()) - 1);
  const bool white = rng.chance(0.15);
  style.albedo = static_cast<float>(white ? rng.uniform(0.72, 0.82) : rng.uniform(0.45, 0.68));
  scene.lighting = randomLighting(o, style.albedo, rng);
  if (empty) return scene;

  const ModelConfig& model = o.models[static_cast<size_t>(modelIndex)];
  scene.model = model.name;
  scene.layers = rng.uniformInt(o.minLayers, o.maxLayers);
  const auto designs = layerDesigns(model.sizeMm[0], model.sizeMm[1]);
  const LayerDesign& design = designs[static_cast<size_t>(rng.uniformInt(0, static_cast<int>(designs.size()) - 1))];
  style.print = PrintStyle::random(rng);
  style.bevel = o.bevels ? static_cast<float>(rng.uniform(0.2, 0.4)) : 0.0f;
  style.bevelWidth = static_cast<float>(rng.uniform(1.2, 2.2));
  size_t prevStart = scene.boxes.size();
  for (int layer = 0; layer < scene.layers; ++layer) {
    Rng layerRng = rng.fork(100 + static_cast<std::uint64_t>(layer));
    const size_t start = scene.boxes.size();
    addLayer(scene, design, model, layer, prevStart, style, o, bank, layerRng);
    prevStart = start;
  }
  return scene;
}

}  // namespace pv::sim
