#include "tests/unit/stereo/top_faces.h"

#include <algorithm>
#include <cmath>

namespace pv::faces {

std::vector<FaceStats> measure(const RangeImage& r, const StereoCalibration& calib,
                               const std::vector<TruthObject>& truth, const std::vector<ModelConfig>& models,
                               double marginMm) {
  const cv::Matx44d& H = calib.cameraToRobot;
  const cv::Matx33d Rc(H(0, 0), H(0, 1), H(0, 2), H(1, 0), H(1, 1), H(1, 2), H(2, 0), H(2, 1), H(2, 2));
  const cv::Vec3d C(H(0, 3), H(1, 3), H(2, 3));
  std::vector<FaceStats> out;
  for (const TruthObject& t : truth) {
    const auto model = std::find_if(models.begin(), models.end(), [&](const ModelConfig& m) { return m.name == t.model; });
    if (model == models.end()) continue;
    const double c = std::cos(t.rz * CV_PI / 180), s = std::sin(t.rz * CV_PI / 180);
    const double halfL = model->sizeMm[0] / 2 - marginMm, halfW = model->sizeMm[1] / 2 - marginMm;
    FaceStats f;
    std::vector<double> err;
    std::vector<cv::Vec3d> pts;
    for (int v = 0; v < r.points.rows; ++v)
      for (int u = 0; u < r.points.cols; ++u) {
        const cv::Vec3d rayCam =
            r.R1.t() * cv::Vec3d((u - r.P1Low(0, 2)) / r.P1Low(0, 0), (v - r.P1Low(1, 2)) / r.P1Low(1, 1), 1);
        const cv::Vec3d d = Rc * rayCam;
        if (std::abs(d[2]) < 1e-9) continue;
        const cv::Vec3d p = C + d * ((t.z - C[2]) / d[2]);
        const double lx = c * (p[0] - t.x) + s * (p[1] - t.y), ly = -s * (p[0] - t.x) + c * (p[1] - t.y);
        if (std::abs(lx) > halfL || std::abs(ly) > halfW) continue;
        ++f.cells;
        const cv::Vec3f q = r.points.at<cv::Vec3f>(v, u);
        if (std::isnan(q[2])) continue;
        ++f.valid;
        const cv::Vec3d pr = Rc * cv::Vec3d(q) + C;
        err.push_back(pr[2] - t.z);
        pts.push_back(pr);
      }
    if (!err.empty()) {
      std::vector<double> sorted = err;
      std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
      f.medianErr = sorted[sorted.size() / 2];
      double sq = 0;
      int n = 0;
      cv::Mat A(0, 3, CV_64F), b(0, 1, CV_64F);
      for (size_t i = 0; i < err.size(); ++i) {
        if (std::abs(err[i] - f.medianErr) > 50) {
          ++f.outliers;
          continue;
        }
        sq += (err[i] - f.medianErr) * (err[i] - f.medianErr), ++n;
        A.push_back(cv::Mat(cv::Matx13d(pts[i][0] - t.x, pts[i][1] - t.y, 1)));
        b.push_back(pts[i][2]);
      }
      f.rmsErr = n ? std::sqrt(sq / n) : 0;
      if (n >= 3) {
        cv::Mat coef;
        cv::solve(A, b, coef, cv::DECOMP_SVD);
        f.planeErr = coef.at<double>(2) - t.z;
      }
    }
    out.push_back(f);
  }
  return out;
}

}  // namespace pv::faces
