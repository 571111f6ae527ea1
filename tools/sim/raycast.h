#pragma once
// Ray casting against the simulated scene: boxes resting flat (rotated about z only) above an
// infinite floor z = 0. Every ray of the simulator goes downwards (the cameras and the
// projector look down), which lets the tile caster stop at the first box whose top lies
// below the nearest hit so far.

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "tools/sim/camera_model.h"

namespace pv::sim {

// Geometry of one box, in the robot frame (mm).
struct SolidBox {
  cv::Point2d centre;  // footprint centre
  double angleRad = 0; // local x axis about z from robot x
  cv::Vec3d size;      // extent along local x, local y, z
  double z0 = 0;       // bottom face height

  double top() const { return z0 + size[2]; }
};

enum Face : std::uint8_t { kTop = 0, kPosX, kNegX, kPosY, kNegY, kBottom, kFaceCount };

// A box prepared for fast intersection.
struct PreparedBox {
  double cx, cy, c, s, hx, hy, z0, z1;
  explicit PreparedBox(const SolidBox& b);
  // Local coordinates of a robot point (x, y only).
  cv::Point2d toLocal(double x, double y) const {
    const double dx = x - cx, dy = y - cy;
    return {c * dx + s * dy, -s * dx + c * dy};
  }
};

struct Hit {
  int box = -1;  // -1: the floor
  int face = kTop;
  double t = 0;  // ray parameter: point = origin + t * dir
};

// Entry of the ray into the box: true with the entry parameter and face when it enters at
// t > 0.
bool intersectBox(const PreparedBox& b, const cv::Vec3d& o, const cv::Vec3d& d, double& t, int& face);

// Reference: tests every box; the floor when nothing is hit. dir.z must be negative.
Hit castAll(const std::vector<PreparedBox>& boxes, const cv::Vec3d& o, const cv::Vec3d& d);

// Boxes binned per image tile of one view, sorted by top height, highest first.
class TileCaster {
 public:
  TileCaster() = default;
  // `boxes` must outlive the caster.
  TileCaster(const std::vector<PreparedBox>& boxes, const CameraModel& view, int tileSize = 16);

  // The nearest hit along the ray of a sample inside pixel (px, py) of the view; identical to
  // castAll for every such ray.
  Hit cast(const cv::Vec3d& o, const cv::Vec3d& d, int px, int py) const;

 private:
  const std::vector<PreparedBox>* boxes_ = nullptr;
  int tile_ = 16, cols_ = 0, rows_ = 0;
  std::vector<int> start_;  // CSR: candidates of tile k are index_[start_[k] .. start_[k+1])
  std::vector<int> index_;
};

}  // namespace pv::sim
