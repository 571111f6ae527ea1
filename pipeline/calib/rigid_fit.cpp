#include "pipeline/calib/rigid_fit.h"

#include <cmath>
#include <string>

#include <Eigen/Dense>
#include <Eigen/Geometry>

namespace pv {
namespace {

using Vec3 = Eigen::Vector3d;

Vec3 toEigen(const cv::Point3d& p) { return {p.x, p.y, p.z}; }

Vec3 centroid(std::span<const cv::Point3d> pts) {
  Vec3 c = Vec3::Zero();
  for (const auto& p : pts) c += toEigen(p);
  return c / static_cast<double>(pts.size());
}

// Checks that a point set spans at least a plane; `what` names it in the error.
Expected<void> checkSpread(std::span<const cv::Point3d> pts, const Vec3& c, const char* what) {
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) {
    const Vec3 d = toEigen(p) - c;
    scatter += d * d.transpose();
  }
  scatter /= static_cast<double>(pts.size());
  // Eigenvalues in increasing order: variances along the principal axes.
  const Eigen::Vector3d var =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter, Eigen::EigenvaluesOnly).eigenvalues();
  const double s0 = std::sqrt(std::max(var[2], 0.0)), s1 = std::sqrt(std::max(var[1], 0.0));
  if (!(s0 > kMinSpread)) return fail(Errc::kInvalidArgument, std::string(what) + " points are coincident");
  if (!(s1 > kMinSpreadRatio * s0))
    return fail(Errc::kInvalidArgument, std::string(what) + " points are collinear (spread across their line " +
                                            std::to_string(s1) + " vs " + std::to_string(s0) + " along it)");
  return {};
}

}  // namespace

Expected<cv::Matx44d> fitRigid(std::span<const cv::Point3d> from, std::span<const cv::Point3d> to) {
  if (from.size() != to.size()) return fail(Errc::kInvalidArgument, "point sets differ in size");
  if (from.size() < 3)
    return fail(Errc::kInvalidArgument, "need at least 3 point pairs, got " + std::to_string(from.size()));
  for (size_t i = 0; i < from.size(); ++i) {
    const cv::Point3d& a = from[i];
    const cv::Point3d& b = to[i];
    if (!std::isfinite(a.x) || !std::isfinite(a.y) || !std::isfinite(a.z) || !std::isfinite(b.x) ||
        !std::isfinite(b.y) || !std::isfinite(b.z))
      return fail(Errc::kInvalidArgument, "pair " + std::to_string(i) + " holds a non-finite coordinate");
  }
  const Vec3 ca = centroid(from), cb = centroid(to);
  if (auto ok = checkSpread(from, ca, "camera-frame"); !ok) return std::unexpected(ok.error());
  if (auto ok = checkSpread(to, cb, "robot-frame"); !ok) return std::unexpected(ok.error());

  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < from.size(); ++i) H += (toEigen(from[i]) - ca) * (toEigen(to[i]) - cb).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d& U = svd.matrixU();
  const Eigen::Matrix3d& V = svd.matrixV();
  // The best orthogonal matrix may be a reflection (noisy or planar data); flipping the
  // axis of the smallest singular value gives the best proper rotation.
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  if ((V * U.transpose()).determinant() < 0) S(2, 2) = -1;
  const Eigen::Matrix3d R = V * S * U.transpose();
  const Vec3 t = cb - R * ca;
  cv::Matx44d T = cv::Matx44d::eye();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) T(r, c) = R(r, c);
    T(r, 3) = t[r];
  }
  return T;
}

cv::Matx44d fitRigidReference(std::span<const cv::Point3d> from, std::span<const cv::Point3d> to) {
  Eigen::Matrix3Xd a(3, from.size()), b(3, to.size());
  for (size_t i = 0; i < from.size(); ++i) {
    a.col(static_cast<Eigen::Index>(i)) = toEigen(from[i]);
    b.col(static_cast<Eigen::Index>(i)) = toEigen(to[i]);
  }
  const Eigen::Matrix4d M = Eigen::umeyama(a, b, false);
  cv::Matx44d T;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) T(r, c) = M(r, c);
  return T;
}

double rigidResiduals(const cv::Matx44d& T, std::span<const cv::Point3d> from, std::span<const cv::Point3d> to,
                      std::span<double> residuals) {
  double sum = 0;
  for (size_t i = 0; i < from.size(); ++i) {
    const cv::Point3d& p = from[i];
    const cv::Point3d q(T(0, 0) * p.x + T(0, 1) * p.y + T(0, 2) * p.z + T(0, 3),
                        T(1, 0) * p.x + T(1, 1) * p.y + T(1, 2) * p.z + T(1, 3),
                        T(2, 0) * p.x + T(2, 1) * p.y + T(2, 2) * p.z + T(2, 3));
    const double e = cv::norm(q - to[i]);
    residuals[i] = e;
    sum += e * e;
  }
  return from.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(from.size()));
}

}  // namespace pv
