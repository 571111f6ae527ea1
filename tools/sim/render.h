#pragma once
// Renders a SimScene into the three images of a scene bundle: left and right with the
// projector on, gray (left camera) with the projector off.
//
// Geometry is exact to far below a pixel: for every pixel of the raw (distorted) image the
// ideal ray comes from the exact inverse of the lens model (cornerRayMap), the ray is cast
// against the boxes analytically, and every pixel that a silhouette or face boundary crosses
// is integrated with 16 samples on an N-rooks pattern (16 distinct x and y offsets, so the
// coverage of a near-axis-aligned edge is resolved in 1/16 px steps). Shading (labels, tape,
// dots, bevels) is sampled at the pixel centre elsewhere. Then the optics' blur, vignetting,
// exposure and sensor noise.

#include <opencv2/core.hpp>

#include "tools/sim/camera_model.h"
#include "tools/sim/materials.h"
#include "tools/sim/sim_scene.h"

namespace pv::sim {

struct RenderOptions {
  bool antiAliasing = true;      // 16 samples in every pixel a boundary crosses
  bool blur = true;              // optical point spread: Gaussian, sigma 0.55 px
  bool vignetting = true;        // cos^4 fall-off, 18 % in the corners
  bool noise = true;             // read + shot noise, see Lighting
  bool projectorShadows = true;  // no dots where the projector cannot see the surface
};

struct StereoImages {
  cv::Mat left, right, gray;  // CV_8UC1
};

// Holds what depends on the rig only (ray maps, vignetting). Thread-safe: render() may be
// called from several threads at once. `bank` and `pattern` must outlive the renderer.
class SceneRenderer {
 public:
  SceneRenderer(const Rig& rig, const TextureBank& bank, const cv::Mat& pattern);

  StereoImages render(const SimScene& scene, const RenderOptions& options) const;
  // The surface point seen through the centre of every raw left-image pixel, in left-camera
  // coordinates (mm): CV_32FC3 of the image size. The floor is seen where nothing else is.
  cv::Mat surfacePoints(const SimScene& scene) const;

  const Rig& rig() const { return rig_; }

 private:
  Rig rig_;
  const TextureBank* bank_;
  cv::Mat pattern_;  // CV_32F, 0..1
  cv::Mat cornersLeft_, cornersRight_;
  cv::Mat vignetteLeft_, vignetteRight_;
};

}  // namespace pv::sim
