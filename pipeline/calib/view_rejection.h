#pragma once
// Outlier views of a calibration: a view whose per-view reprojection RMS stands out from the
// others (robust statistics: median and MAD) is dropped, and the calibration is run again.

#include <string>
#include <vector>

namespace pv {

struct ViewRejection {
  double maxViewRms = 1.0;     // px: a view above this is always an outlier
  double outlierSigmas = 3.0;  // outlier: above median + k * 1.4826 * MAD ...
  double outlierRatio = 2.0;   // ... and above this many times the median
};

// Index of the worst outlier among `scores` (per-view RMS, px), or -1 when there is none;
// `why` then holds the verdict for the report. `scores` must not be empty.
int worstOutlierView(const std::vector<double>& scores, const ViewRejection& rule, std::string& why);

// One step of the rejection loop: scores[k] belongs to views[active[k]]. Marks the worst
// outlier's report `rejected` with the verdict and takes it out of `active`; false when
// there is none (the loop is done). Reports need a `std::string rejected`.
template <class ViewReport>
bool dropWorstView(const std::vector<double>& scores, const ViewRejection& rule, std::vector<size_t>& active,
                   std::vector<ViewReport>& views) {
  std::string why;
  const int worst = worstOutlierView(scores, rule, why);
  if (worst < 0) return false;
  views[active[static_cast<size_t>(worst)]].rejected = why;
  active.erase(active.begin() + worst);
  return true;
}

}  // namespace pv
