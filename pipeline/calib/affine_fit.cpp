#include "pipeline/calib/affine_fit.h"

#include <string>

#include <Eigen/Dense>

#include "common/angles.h"
#include "pipeline/calib/rigid_fit.h"

namespace pv {
namespace {

// Principal spreads (largest, smallest) of a 2-D point set given its centred scatter.
std::pair<double, double> spreads(const Eigen::Matrix2d& scatter) {
  const Eigen::Vector2d var =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(scatter, Eigen::EigenvaluesOnly).eigenvalues();
  return {std::sqrt(std::max(var[1], 0.0)), std::sqrt(std::max(var[0], 0.0))};
}

Expected<void> checkSpread(const Eigen::Matrix2d& scatter, const char* what) {
  const auto [s0, s1] = spreads(scatter);
  if (!(s0 > kMinSpread)) return fail(Errc::kInvalidArgument, std::string(what) + " points are coincident");
  if (!(s1 > kMinSpreadRatio * s0))
    return fail(Errc::kInvalidArgument, std::string(what) + " points are collinear (spread across their line " +
                                            std::to_string(s1) + " vs " + std::to_string(s0) + " along it)");
  return {};
}

double unwrapNear(double deg, double ref) { return ref + wrapAngleDeg(deg - ref); }

}  // namespace

Expected<PlaneCalibration> fitPlaneAffine(std::span<const PlanePair> pairs) {
  const size_t n = pairs.size();
  if (n < 3) return fail(Errc::kInvalidArgument, "need at least 3 point pairs, got " + std::to_string(n));
  size_t withTheta = 0;
  for (size_t i = 0; i < n; ++i) {
    const PlanePair& p = pairs[i];
    if (!std::isfinite(p.u) || !std::isfinite(p.v) || !std::isfinite(p.x) || !std::isfinite(p.y) || std::isinf(p.theta))
      return fail(Errc::kInvalidArgument, "pair " + std::to_string(i) + " holds a non-finite number");
    if (!std::isnan(p.theta)) ++withTheta;
  }
  if (withTheta != 0 && withTheta != n)
    return fail(Errc::kInvalidArgument, "theta is given for " + std::to_string(withTheta) + " of " + std::to_string(n) +
                                            " pairs; give it for all or none");
  const bool fitTheta = withTheta == n;

  // Centring keeps the normal equations well conditioned for pixel coordinates in the
  // thousands; the offset column then decouples.
  Eigen::Vector2d cImg = Eigen::Vector2d::Zero(), cXY = Eigen::Vector2d::Zero();
  double cTheta = 0;
  const double thetaRef = fitTheta ? pairs[0].theta : 0.0;
  for (const auto& p : pairs) {
    cImg += Eigen::Vector2d(p.u, p.v);
    cXY += Eigen::Vector2d(p.x, p.y);
    if (fitTheta) cTheta += unwrapNear(p.theta, thetaRef);
  }
  cImg /= static_cast<double>(n);
  cXY /= static_cast<double>(n);
  cTheta /= static_cast<double>(n);
  Eigen::Matrix2d M = Eigen::Matrix2d::Zero(), robotScatter = Eigen::Matrix2d::Zero();
  Eigen::Matrix<double, 2, 3> B = Eigen::Matrix<double, 2, 3>::Zero();  // columns: x, y, theta
  for (const auto& p : pairs) {
    const Eigen::Vector2d a = Eigen::Vector2d(p.u, p.v) - cImg;
    const Eigen::Vector2d r = Eigen::Vector2d(p.x, p.y) - cXY;
    M += a * a.transpose();
    robotScatter += r * r.transpose();
    B.col(0) += a * r.x();
    B.col(1) += a * r.y();
    if (fitTheta) B.col(2) += a * (unwrapNear(p.theta, thetaRef) - cTheta);
  }
  if (auto ok = checkSpread(M / static_cast<double>(n), "image"); !ok) return std::unexpected(ok.error());
  if (auto ok = checkSpread(robotScatter / static_cast<double>(n), "robot"); !ok) return std::unexpected(ok.error());
  const Eigen::Matrix<double, 2, 3> X = M.ldlt().solve(B);  // row r: d(col)/du, d(col)/dv

  PlaneCalibration c;
  for (int k = 0; k < 2; ++k) {
    c.xy(k, 0) = X(0, k);
    c.xy(k, 1) = X(1, k);
    c.xy(k, 2) = cXY[k] - X(0, k) * cImg.x() - X(1, k) * cImg.y();
  }
  if (fitTheta) c.theta = cv::Vec3d(X(0, 2), X(1, 2), cTheta - X(0, 2) * cImg.x() - X(1, 2) * cImg.y());
  c.pairs = static_cast<int>(n);
  double sumMm = 0, sumDeg = 0;
  for (const auto& p : pairs) {
    const PlanePose q = imageToRobot(c, p.u, p.v, 0.0);
    sumMm += (q.x - p.x) * (q.x - p.x) + (q.y - p.y) * (q.y - p.y);
    if (fitTheta) {
      const double d = wrapAngleDeg(q.rz - p.theta);
      sumDeg += d * d;
    }
  }
  c.rmseMm = std::sqrt(sumMm / static_cast<double>(n));
  c.rmseDeg = fitTheta ? std::sqrt(sumDeg / static_cast<double>(n)) : -1.0;
  return c;
}

PlaneCalibration fitPlaneAffineReference(std::span<const PlanePair> pairs) {
  const auto n = static_cast<Eigen::Index>(pairs.size());
  const bool fitTheta = n > 0 && !std::isnan(pairs[0].theta);
  Eigen::MatrixXd A(3, n), Y(fitTheta ? 3 : 2, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const PlanePair& p = pairs[static_cast<size_t>(i)];
    A.col(i) << p.u, p.v, 1.0;
    Y(0, i) = p.x;
    Y(1, i) = p.y;
    if (fitTheta) Y(2, i) = unwrapNear(p.theta, pairs[0].theta);
  }
  // T = Y A^+, A^+ = pinv of the 3 x n matrix of [u v 1] columns.
  const Eigen::MatrixXd pinv = A.completeOrthogonalDecomposition().pseudoInverse();
  const Eigen::MatrixXd T = Y * pinv;
  PlaneCalibration c;
  for (int r = 0; r < 2; ++r)
    for (int k = 0; k < 3; ++k) c.xy(r, k) = T(r, k);
  if (fitTheta) c.theta = cv::Vec3d(T(2, 0), T(2, 1), T(2, 2));
  c.pairs = static_cast<int>(n);
  return c;
}

void planeResiduals(const PlaneCalibration& calib, std::span<const PlanePair> pairs, std::span<double> mm,
                    std::span<double> deg) {
  for (size_t i = 0; i < pairs.size(); ++i) {
    const PlanePair& p = pairs[i];
    const PlanePose q = imageToRobot(calib, p.u, p.v, 0.0);
    mm[i] = std::hypot(q.x - p.x, q.y - p.y);
    deg[i] = calib.theta && !std::isnan(p.theta) ? std::abs(wrapAngleDeg(q.rz - p.theta)) : 0.0;
  }
}

}  // namespace pv
