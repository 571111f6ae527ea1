#include "pipeline/match2d/ncc_kernel.h"

#include <cmath>

#include <opencv2/imgproc.hpp>

namespace pv::match2d {

void makeProbe(const cv::Mat& templ, const cv::Mat& mask, NccProbe& out) {
  out.runs.clear();
  out.tz.clear();
  out.size = templ.size();
  double sum = 0;
  for (int y = 0; y < templ.rows; ++y) {
    const uchar* m = mask.ptr<uchar>(y);
    const uchar* t = templ.ptr<uchar>(y);
    for (int x = 0; x < templ.cols;) {
      if (!m[x]) { ++x; continue; }
      const int x0 = x;
      while (x < templ.cols && m[x]) {
        out.tz.push_back(t[x]);
        sum += t[x];
        ++x;
      }
      out.runs.push_back({y, x0, x - x0, static_cast<int>(out.tz.size()) - (x - x0)});
    }
  }
  out.count = static_cast<int>(out.tz.size());
  const float mean = out.count ? static_cast<float>(sum / out.count) : 0.f;
  out.tNorm2 = 0;
  for (float& v : out.tz) {
    v -= mean;
    out.tNorm2 += static_cast<double>(v) * v;
  }
}

void prepareNccImage(const cv::Mat& gray, NccImage& out) {
  gray.convertTo(out.f32, CV_32F);
  cv::integral(gray, out.sum, out.sqsum, CV_64F, CV_64F);
}

void nccWindow(const NccImage& img, const NccProbe& probe, cv::Point origin, cv::Size count,
               cv::Mat& out) {
  out.create(count, CV_32F);
  const double n = probe.count;
  for (int j = 0; j < count.height; ++j)
    for (int i = 0; i < count.width; ++i) {
      const int ox = origin.x + i, oy = origin.y + j;
      double s = 0, s2 = 0, st = 0;
      for (const NccProbe::Run& r : probe.runs) {
        const int y = oy + r.y, x0 = ox + r.x0, x1 = x0 + r.len;
        const double* a = img.sum.ptr<double>(y);
        const double* b = img.sum.ptr<double>(y + 1);
        s += b[x1] - a[x1] - b[x0] + a[x0];
        const double* a2 = img.sqsum.ptr<double>(y);
        const double* b2 = img.sqsum.ptr<double>(y + 1);
        s2 += b2[x1] - a2[x1] - b2[x0] + a2[x0];
        const float* p = img.f32.ptr<float>(y) + x0;
        const float* t = probe.tz.data() + r.offset;
        float acc = 0;
#pragma omp simd reduction(+ : acc)
        for (int k = 0; k < r.len; ++k) acc += p[k] * t[k];
        st += acc;
      }
      const double var = s2 - s * s / n;
      const double den = std::sqrt(std::max(var, 0.0) * probe.tNorm2);
      out.at<float>(j, i) = den > 1e-6 * n ? static_cast<float>(st / den) : 0.f;
    }
}

}  // namespace pv::match2d
