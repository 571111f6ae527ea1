#include "pipeline/calib/view_rejection.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace pv {
namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2.0;
}

}  // namespace

int worstOutlierView(const std::vector<double>& scores, const ViewRejection& rule, std::string& why) {
  const double med = median(scores);
  std::vector<double> dev;
  for (double s : scores) dev.push_back(std::abs(s - med));
  const double sigma = 1.4826 * median(dev);
  // Both relative tests must agree, so a tight set of good views (tiny MAD) keeps its views;
  // the absolute limit catches a set where many views are bad.
  const double limit = std::min(rule.maxViewRms, std::max(med + rule.outlierSigmas * sigma, rule.outlierRatio * med));
  const auto worst = std::max_element(scores.begin(), scores.end());
  if (*worst <= limit) return -1;
  char buf[160];
  std::snprintf(buf, sizeof buf, "outlier: per-view RMS %.3f px above the limit %.3f px (median %.3f px)", *worst,
                limit, med);
  why = buf;
  return static_cast<int>(worst - scores.begin());
}

}  // namespace pv
