#include "pipeline/truth_match.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "common/angles.h"

namespace pv {

std::vector<TruthPair> matchToTruth(const std::vector<Detection>& dets, const std::vector<TruthObject>& truth,
                                    const std::vector<ModelConfig>& models, const TruthTolerance& tol) {
  auto period = [&](const std::string& model) {
    for (const ModelConfig& m : models)
      if (m.name == model) return m.symmetryDeg();
    return 360.0;
  };
  std::vector<TruthPair> all;
  for (size_t i = 0; i < dets.size(); ++i)
    for (size_t j = 0; j < truth.size(); ++j) {
      if (dets[i].model != truth[j].model) continue;
      TruthPair p{static_cast<int>(i), static_cast<int>(j), std::hypot(dets[i].x - truth[j].x, dets[i].y - truth[j].y),
                  angleDiffDeg(dets[i].rz, truth[j].rz, period(truth[j].model)), std::abs(dets[i].z - truth[j].z)};
      if (p.dxy <= tol.mm && p.drz <= tol.deg && p.dz <= tol.zMm) all.push_back(p);
    }
  std::sort(all.begin(), all.end(), [](const TruthPair& x, const TruthPair& y) { return x.dxy < y.dxy; });
  std::vector<TruthPair> out;
  std::vector<char> usedD(dets.size(), 0), usedT(truth.size(), 0);
  for (const TruthPair& p : all)
    if (!usedD[p.det] && !usedT[p.truth]) {
      usedD[p.det] = usedT[p.truth] = 1;
      out.push_back(p);
    }
  return out;
}

}  // namespace pv
