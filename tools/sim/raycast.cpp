#include "tools/sim/raycast.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pv::sim {

PreparedBox::PreparedBox(const SolidBox& b)
    : cx(b.centre.x), cy(b.centre.y), c(std::cos(b.angleRad)), s(std::sin(b.angleRad)), hx(b.size[0] / 2),
      hy(b.size[1] / 2), z0(b.z0), z1(b.z0 + b.size[2]) {}

bool intersectBox(const PreparedBox& b, const cv::Vec3d& o, const cv::Vec3d& d, double& t, int& face) {
  const cv::Point2d lo = b.toLocal(o[0], o[1]);
  const double ldx = b.c * d[0] + b.s * d[1], ldy = -b.s * d[0] + b.c * d[1];
  double tNear = -std::numeric_limits<double>::infinity(), tFar = std::numeric_limits<double>::infinity();
  int nearFace = kTop;
  auto slab = [&](double org, double dir, double lo0, double hi0, int faceLo, int faceHi) {
    if (std::abs(dir) < 1e-15) return org >= lo0 && org <= hi0;
    double t1 = (lo0 - org) / dir, t2 = (hi0 - org) / dir;
    int f = faceLo;
    if (t1 > t2) {
      std::swap(t1, t2);
      f = faceHi;
    }
    if (t1 > tNear) {
      tNear = t1;
      nearFace = f;
    }
    tFar = std::min(tFar, t2);
    return true;
  };
  if (!slab(lo.x, ldx, -b.hx, b.hx, kNegX, kPosX)) return false;
  if (!slab(lo.y, ldy, -b.hy, b.hy, kNegY, kPosY)) return false;
  if (!slab(o[2], d[2], b.z0, b.z1, kBottom, kTop)) return false;
  if (tNear > tFar || tNear <= 0) return false;
  t = tNear;
  face = nearFace;
  return true;
}

Hit castAll(const std::vector<PreparedBox>& boxes, const cv::Vec3d& o, const cv::Vec3d& d) {
  Hit best{-1, kTop, -o[2] / d[2]};
  for (size_t i = 0; i < boxes.size(); ++i) {
    double t;
    int face;
    if (intersectBox(boxes[i], o, d, t, face) && t < best.t) best = Hit{static_cast<int>(i), face, t};
  }
  return best;
}

TileCaster::TileCaster(const std::vector<PreparedBox>& boxes, const CameraModel& view, int tileSize)
    : boxes_(&boxes), tile_(tileSize) {
  cols_ = (view.size.width + tile_ - 1) / tile_;
  rows_ = (view.size.height + tile_ - 1) / tile_;
  std::vector<std::vector<int>> bins(static_cast<size_t>(cols_) * rows_);
  constexpr int kSteps = 8;     // samples per edge: the distorted edge bulges < 0.1 px between
  constexpr double kMargin = 1.5;  // pixels
  for (size_t i = 0; i < boxes.size(); ++i) {
    const PreparedBox& p = boxes[i];
    double minU = 1e300, maxU = -1e300, minV = 1e300, maxV = -1e300;
    bool all = true;
    const double xs[2] = {-p.hx, p.hx}, ys[2] = {-p.hy, p.hy}, zs[2] = {p.z0, p.z1};
    auto corner = [&](int ix, int iy, int iz) {
      const double lx = xs[ix], ly = ys[iy];
      return cv::Vec3d(p.cx + p.c * lx - p.s * ly, p.cy + p.s * lx + p.c * ly, zs[iz]);
    };
    for (int e = 0; e < 12 && all; ++e) {
      // The 12 edges: 4 along each axis.
      const int axis = e / 4, k = e % 4;
      int a[3], bb[3];
      a[axis] = 0;
      bb[axis] = 1;
      a[(axis + 1) % 3] = bb[(axis + 1) % 3] = k & 1;
      a[(axis + 2) % 3] = bb[(axis + 2) % 3] = (k >> 1) & 1;
      const cv::Vec3d pa = corner(a[0], a[1], a[2]), pb = corner(bb[0], bb[1], bb[2]);
      for (int sIdx = 0; sIdx <= kSteps; ++sIdx) {
        bool front = false;
        const cv::Point2d q = view.project(pa + (pb - pa) * (sIdx / double(kSteps)), &front);
        if (!front) {
          all = false;
          break;
        }
        minU = std::min(minU, q.x);
        maxU = std::max(maxU, q.x);
        minV = std::min(minV, q.y);
        maxV = std::max(maxV, q.y);
      }
    }
    int tx0 = 0, tx1 = cols_ - 1, ty0 = 0, ty1 = rows_ - 1;
    if (all) {
      if (maxU + kMargin < -0.5 || maxV + kMargin < -0.5 || minU - kMargin > view.size.width - 0.5 ||
          minV - kMargin > view.size.height - 0.5)
        continue;
      auto tileOf = [&](double pix, int n) {
        const int idx = static_cast<int>(std::floor(pix + 0.5));
        return std::clamp(idx < 0 ? -1 : idx / tile_, 0, n - 1);
      };
      tx0 = tileOf(minU - kMargin, cols_);
      tx1 = tileOf(maxU + kMargin, cols_);
      ty0 = tileOf(minV - kMargin, rows_);
      ty1 = tileOf(maxV + kMargin, rows_);
    }
    for (int ty = ty0; ty <= ty1; ++ty)
      for (int tx = tx0; tx <= tx1; ++tx) bins[static_cast<size_t>(ty) * cols_ + tx].push_back(static_cast<int>(i));
  }
  start_.assign(bins.size() + 1, 0);
  for (size_t k = 0; k < bins.size(); ++k) {
    auto& bin = bins[k];
    std::stable_sort(bin.begin(), bin.end(), [&](int a, int b) { return boxes[a].z1 > boxes[b].z1; });
    start_[k + 1] = start_[k] + static_cast<int>(bin.size());
    index_.insert(index_.end(), bin.begin(), bin.end());
  }
}

Hit TileCaster::cast(const cv::Vec3d& o, const cv::Vec3d& d, int px, int py) const {
  Hit best{-1, kTop, -o[2] / d[2]};
  double bestZ = 0;
  const int tx = std::clamp(px / tile_, 0, cols_ - 1), ty = std::clamp(py / tile_, 0, rows_ - 1);
  const int k = ty * cols_ + tx;
  const auto& boxes = *boxes_;
  for (int n = start_[k]; n < start_[k + 1]; ++n) {
    const PreparedBox& b = boxes[index_[n]];
    if (b.z1 < bestZ) break;  // everything further down the list is hit later, if at all
    double t;
    int face;
    if (intersectBox(b, o, d, t, face) && t < best.t) {
      best = Hit{index_[n], face, t};
      bestZ = o[2] + t * d[2];
    }
  }
  return best;
}

}  // namespace pv::sim
