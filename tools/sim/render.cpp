#include "tools/sim/render.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "tools/sim/raycast.h"
#include "tools/sim/rng.h"

namespace pv::sim {
namespace {

constexpr int kShadowScale = 4;   // shadow map texels per pattern cell (per axis)
constexpr int kSamples = 16;      // N-rooks samples per boundary pixel
constexpr double kFalloffMm = 2600;  // distance at which the projector's irradiance is 1

struct ShadeContext {
  const SimScene* scene;
  const std::vector<PreparedBox>* boxes;
  const TextureBank* bank;
  const cv::Mat* pattern;
  const CameraModel* projector;
  const cv::Mat* shadow;  // projector depth per shadow texel; empty: no shadows
};

struct Radiance {
  float ambient = 0, projector = 0;
};

// Sub-pixel sample offsets within the pixel, in [0, 1): rank-1 lattice (k, 5k + 3 mod 16) / 16.
struct SamplePattern {
  float ox[kSamples], oy[kSamples];
  SamplePattern() {
    for (int k = 0; k < kSamples; ++k) {
      ox[k] = (k + 0.5f) / kSamples;
      oy[k] = ((k * 5 + 3) % kSamples + 0.5f) / kSamples;
    }
  }
};
const SamplePattern kPattern;

float bilinear01(const cv::Mat& m, double x, double y) {
  if (x < -0.5 || y < -0.5 || x > m.cols - 0.5 || y > m.rows - 0.5) return 0.0f;
  x = std::clamp(x, 0.0, m.cols - 1.0);
  y = std::clamp(y, 0.0, m.rows - 1.0);
  const int x0 = std::min(static_cast<int>(x), m.cols - 2), y0 = std::min(static_cast<int>(y), m.rows - 2);
  const float ax = static_cast<float>(x - x0), ay = static_cast<float>(y - y0);
  const float* r0 = m.ptr<float>(y0);
  const float* r1 = m.ptr<float>(y0 + 1);
  return (1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x0 + 1]) + ay * ((1 - ax) * r1[x0] + ax * r1[x0 + 1]);
}

float projectorLight(const ShadeContext& ctx, const cv::Vec3d& p, const cv::Vec3d& normal) {
  const CameraModel& pr = *ctx.projector;
  const cv::Vec3d toProj = pr.centre - p;
  const double dist = cv::norm(toProj);
  const double cosine = normal.dot(toProj) / dist;
  if (cosine <= 0) return 0.0f;
  const cv::Vec3d pc = pr.toCamera(p);
  if (pc[2] <= 1) return 0.0f;
  const double u = pr.K(0, 0) * pc[0] / pc[2] + pr.K(0, 2), v = pr.K(1, 1) * pc[1] / pc[2] + pr.K(1, 2);
  const float dot = bilinear01(*ctx.pattern, u, v);
  if (dot <= 0) return 0.0f;
  if (!ctx.shadow->empty()) {
    const int su = static_cast<int>(std::floor((u + 0.5) * kShadowScale));
    const int sv = static_cast<int>(std::floor((v + 0.5) * kShadowScale));
    if (su >= 0 && sv >= 0 && su < ctx.shadow->cols && sv < ctx.shadow->rows) {
      // The bias covers the depth change across one texel on surfaces the projector grazes.
      const double bias = 3.0 + 12.0 * (1.0 - cosine);
      if (pc[2] > ctx.shadow->at<float>(sv, su) + bias) return 0.0f;
    }
  }
  const double falloff = (kFalloffMm * kFalloffMm) / (dist * dist);
  return static_cast<float>(dot * cosine * falloff);
}

float woodAlbedo(const SimBox& sb, const TextureBank& bank, double lx, double ly) {
  const bool alongX = sb.solid.size[0] >= sb.solid.size[1];
  const double along = alongX ? lx : ly, across = alongX ? ly : lx;
  return sb.albedo * (1.0f + 0.12f * sampleWrap(bank.grain, sb.noiseOffset.x + along, sb.noiseOffset.y + across * 2));
}

float boxAlbedo(const SimBox& sb, const TextureBank& bank, double lx, double ly) {
  if (sb.material == Material::kWood) return woodAlbedo(sb, bank, lx, ly);
  if (sb.material == Material::kMatte) return sb.albedo;
  return sb.albedo * (1.0f + 0.035f * sampleWrap(bank.mottle, sb.noiseOffset.x + lx, sb.noiseOffset.y + ly));
}

Radiance shade(const ShadeContext& ctx, const Hit& hit, const cv::Vec3d& o, const cv::Vec3d& d) {
  const SimScene& scene = *ctx.scene;
  const cv::Vec3d p = o + d * hit.t;
  cv::Vec3d normal(0, 0, 1);
  float albedo, ambient = 1.0f;
  if (hit.box < 0) {
    albedo = scene.floorAlbedo * (1.0f + 0.08f * sampleWrap(ctx.bank->concrete, p[0] / 2, p[1] / 2));
  } else {
    const PreparedBox& b = (*ctx.boxes)[static_cast<size_t>(hit.box)];
    const SimBox& sb = scene.boxes[static_cast<size_t>(hit.box)];
    const cv::Point2d l = b.toLocal(p[0], p[1]);
    if (hit.face == kTop) {
      albedo = sb.topTexture >= 0
                   ? sampleClamp8(scene.textures[static_cast<size_t>(sb.topTexture)], l.x + b.hx - 0.5, b.hy - l.y - 0.5)
                   : boxAlbedo(sb, *ctx.bank, l.x, l.y);
      if (sb.bevel > 0) {
        const double edge = std::min(b.hx - std::abs(l.x), b.hy - std::abs(l.y)) / sb.bevelWidthMm;
        ambient *= 1.0f - sb.bevel * static_cast<float>(std::exp(-edge * edge));
      }
    } else {
      switch (hit.face) {
        case kPosX: normal = {b.c, b.s, 0}; break;
        case kNegX: normal = {-b.c, -b.s, 0}; break;
        case kPosY: normal = {-b.s, b.c, 0}; break;
        default: normal = {b.s, -b.c, 0}; break;
      }
      const bool xFace = hit.face == kPosX || hit.face == kNegX;
      albedo = 0.97f * boxAlbedo(sb, *ctx.bank, xFace ? p[2] : l.x, xFace ? l.y : p[2]);
      // Light from above reaches a vertical face less, and less deep down in a gap.
      const double height = std::clamp((p[2] - b.z0) / (b.z1 - b.z0), 0.0, 1.0);
      ambient = static_cast<float>(0.42 * (0.55 + 0.45 * height));
      if (sb.bevel > 0) {
        const double fromTop = (b.z1 - p[2]) / sb.bevelWidthMm;
        ambient *= 1.0f - sb.bevel * static_cast<float>(std::exp(-fromTop * fromTop));
      }
    }
  }
  const Lighting& light = scene.lighting;
  ambient *= static_cast<float>(1.0 + light.gradX * p[0] / 1000.0 + light.gradY * p[1] / 1000.0);
  return {albedo * ambient, albedo * projectorLight(ctx, p, normal)};
}

int faceId(const Hit& h) { return h.box < 0 ? 0 : 1 + h.box * kFaceCount + h.face; }

// One view: radiance per pixel (ambient and projector part) for the camera `cam`.
void traceView(const CameraModel& cam, const cv::Mat& corners, const TileCaster& caster, const ShadeContext& ctx,
               bool antiAlias, cv::Mat& ambient, cv::Mat& projector) {
  const cv::Size size = cam.size;
  ambient.create(size, CV_32F);
  projector.create(size, CV_32F);
  cv::Mat ids(size, CV_32S);
  const cv::Matx33d& R = cam.camToRobot;
  const cv::Vec3d o = cam.centre;
  auto rayAt = [&](const cv::Vec2f* c0, const cv::Vec2f* c1, int px, float ox, float oy) {
    const cv::Vec2f top = c0[px] * (1 - ox) + c0[px + 1] * ox, bottom = c1[px] * (1 - ox) + c1[px + 1] * ox;
    const cv::Vec2f n = top * (1 - oy) + bottom * oy;
    return R * cv::Vec3d(n[0], n[1], 1.0);
  };
  cv::parallel_for_(cv::Range(0, size.height), [&](const cv::Range& rows) {
    for (int py = rows.start; py < rows.end; ++py) {
      const auto* c0 = corners.ptr<cv::Vec2f>(py);
      const auto* c1 = corners.ptr<cv::Vec2f>(py + 1);
      float* a = ambient.ptr<float>(py);
      float* pj = projector.ptr<float>(py);
      int* id = ids.ptr<int>(py);
      for (int px = 0; px < size.width; ++px) {
        const cv::Vec3d d = rayAt(c0, c1, px, 0.5f, 0.5f);
        const Hit hit = caster.cast(o, d, px, py);
        id[px] = faceId(hit);
        const Radiance r = shade(ctx, hit, o, d);
        a[px] = r.ambient;
        pj[px] = r.projector;
      }
    }
  });
  if (!antiAlias) return;
  cv::parallel_for_(cv::Range(0, size.height), [&](const cv::Range& rows) {
    for (int py = rows.start; py < rows.end; ++py) {
      const auto* c0 = corners.ptr<cv::Vec2f>(py);
      const auto* c1 = corners.ptr<cv::Vec2f>(py + 1);
      const int* up = ids.ptr<int>(std::max(0, py - 1));
      const int* mid = ids.ptr<int>(py);
      const int* down = ids.ptr<int>(std::min(size.height - 1, py + 1));
      for (int px = 0; px < size.width; ++px) {
        const int l = std::max(0, px - 1), r = std::min(size.width - 1, px + 1), self = mid[px];
        if (up[l] == self && up[px] == self && up[r] == self && mid[l] == self && mid[r] == self && down[l] == self &&
            down[px] == self && down[r] == self)
          continue;
        float sa = 0, sp = 0;
        for (int k = 0; k < kSamples; ++k) {
          const cv::Vec3d d = rayAt(c0, c1, px, kPattern.ox[k], kPattern.oy[k]);
          const Radiance rad = shade(ctx, caster.cast(o, d, px, py), o, d);
          sa += rad.ambient;
          sp += rad.projector;
        }
        ambient.at<float>(py, px) = sa / kSamples;
        projector.at<float>(py, px) = sp / kSamples;
      }
    }
  });
}

// Depth along the projector's axis of the first surface it lights, per shadow texel.
cv::Mat shadowMap(const CameraModel& projector, const std::vector<PreparedBox>& boxes) {
  CameraModel view = projector;
  view.size = cv::Size(projector.size.width * kShadowScale, projector.size.height * kShadowScale);
  view.K(0, 0) *= kShadowScale;
  view.K(1, 1) *= kShadowScale;
  view.K(0, 2) = (projector.K(0, 2) + 0.5) * kShadowScale - 0.5;
  view.K(1, 2) = (projector.K(1, 2) + 0.5) * kShadowScale - 0.5;
  const TileCaster caster(boxes, view);
  cv::Mat depth(view.size, CV_32F);
  cv::parallel_for_(cv::Range(0, view.size.height), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v) {
      float* row = depth.ptr<float>(v);
      for (int u = 0; u < view.size.width; ++u) {
        const cv::Vec3d d = view.camToRobot * cv::Vec3d((u - view.K(0, 2)) / view.K(0, 0), (v - view.K(1, 2)) / view.K(1, 1), 1);
        row[u] = static_cast<float>(caster.cast(view.centre, d, u, v).t);  // camera-frame z of d is 1
      }
    }
  });
  return depth;
}

cv::Mat vignette(const cv::Mat& corners) {
  cv::Mat v(corners.rows - 1, corners.cols - 1, CV_32F);
  for (int y = 0; y < v.rows; ++y)
    for (int x = 0; x < v.cols; ++x) {
      const cv::Vec2f n = 0.25f * (corners.at<cv::Vec2f>(y, x) + corners.at<cv::Vec2f>(y, x + 1) +
                                   corners.at<cv::Vec2f>(y + 1, x) + corners.at<cv::Vec2f>(y + 1, x + 1));
      const double c2 = 1.0 / (1.0 + n.dot(n));  // cos^2 of the angle off axis
      v.at<float>(y, x) = static_cast<float>(1.0 - 0.6 * (1.0 - c2 * c2));
    }
  return v;
}

// Exposure, optics and sensor: radiance -> 8-bit image.
cv::Mat expose(const cv::Mat& radiance, const cv::Mat* vig, const Lighting& light, bool blur, bool noise,
               std::uint64_t noiseKey) {
  cv::Mat img = radiance.clone();
  if (vig) img = img.mul(*vig);
  if (blur) cv::GaussianBlur(img, img, cv::Size(5, 5), 0.55, 0.55, cv::BORDER_REPLICATE);
  cv::Mat out(img.size(), CV_8U);
  cv::parallel_for_(cv::Range(0, img.rows), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      const float* in = img.ptr<float>(y);
      auto* o = out.ptr<std::uint8_t>(y);
      for (int x = 0; x < img.cols; ++x) {
        double v = light.black + in[x];
        if (noise) {
          // Sum of four 16-bit uniforms (Irwin-Hall), scaled to unit variance: Gaussian
          // enough for sensor noise and far cheaper than Box-Muller.
          const std::uint64_t h = hash64(noiseKey, static_cast<std::uint64_t>(y) * img.cols + x);
          const double sum = static_cast<double>((h & 0xffff) + ((h >> 16) & 0xffff) + ((h >> 32) & 0xffff) + (h >> 48));
          const double g = (sum / 65536.0 - 2.0) * 1.7320508075688772;
          v += g * std::sqrt(light.noiseRead * light.noiseRead + light.noiseShot * std::max(0.0, v));
        }
        o[x] = cv::saturate_cast<std::uint8_t>(v);
      }
    }
  });
  return out;
}

}  // namespace

SceneRenderer::SceneRenderer(const Rig& rig, const TextureBank& bank, const cv::Mat& pattern)
    : rig_(rig), bank_(&bank) {
  pattern.convertTo(pattern_, CV_32F, 1.0 / 255.0);
  cornersLeft_ = cornerRayMap(rig_.left);
  cornersRight_ = cornerRayMap(rig_.right);
  vignetteLeft_ = vignette(cornersLeft_);
  vignetteRight_ = vignette(cornersRight_);
}

cv::Mat SceneRenderer::surfacePoints(const SimScene& scene) const {
  std::vector<PreparedBox> boxes;
  boxes.reserve(scene.boxes.size());
  for (const SimBox& b : scene.boxes) boxes.emplace_back(b.solid);
  const CameraModel& cam = rig_.left;
  const TileCaster caster(boxes, cam);
  cv::Mat points(cam.size, CV_32FC3);
  cv::parallel_for_(cv::Range(0, cam.size.height), [&](const cv::Range& rows) {
    for (int py = rows.start; py < rows.end; ++py) {
      const auto* c0 = cornersLeft_.ptr<cv::Vec2f>(py);
      const auto* c1 = cornersLeft_.ptr<cv::Vec2f>(py + 1);
      auto* out = points.ptr<cv::Vec3f>(py);
      for (int px = 0; px < cam.size.width; ++px) {
        const cv::Vec2f n = 0.25f * (c0[px] + c0[px + 1] + c1[px] + c1[px + 1]);
        const cv::Vec3d local(n[0], n[1], 1.0);
        const Hit hit = caster.cast(cam.centre, cam.camToRobot * local, px, py);
        out[px] = cv::Vec3f(local * hit.t);  // camera-frame ray scaled to the hit
      }
    }
  });
  return points;
}

StereoImages SceneRenderer::render(const SimScene& scene, const RenderOptions& options) const {
  std::vector<PreparedBox> boxes;
  boxes.reserve(scene.boxes.size());
  for (const SimBox& b : scene.boxes) boxes.emplace_back(b.solid);
  const cv::Mat shadow = options.projectorShadows ? shadowMap(rig_.projector, boxes) : cv::Mat();
  const ShadeContext ctx{&scene, &boxes, bank_, &pattern_, &rig_.projector, &shadow};

  const Lighting& light = scene.lighting;
  StereoImages out;
  cv::Mat ambient, projector;
  {
    const TileCaster caster(boxes, rig_.left);
    traceView(rig_.left, cornersLeft_, caster, ctx, options.antiAliasing, ambient, projector);
    const cv::Mat* vig = options.vignetting ? &vignetteLeft_ : nullptr;
    out.gray = expose(ambient * light.grayGain, vig, light, options.blur, options.noise, hash64(scene.noiseSeed, 1));
    out.left = expose(ambient * light.onAmbientGain + projector * light.projectorGain, vig, light, options.blur,
                      options.noise, hash64(scene.noiseSeed, 2));
  }
  {
    const TileCaster caster(boxes, rig_.right);
    traceView(rig_.right, cornersRight_, caster, ctx, options.antiAliasing, ambient, projector);
    const cv::Mat* vig = options.vignetting ? &vignetteRight_ : nullptr;
    out.right = expose((ambient * light.onAmbientGain + projector * light.projectorGain) * light.rightGain, vig, light,
                       options.blur, options.noise, hash64(scene.noiseSeed, 3));
  }
  return out;
}

}  // namespace pv::sim
