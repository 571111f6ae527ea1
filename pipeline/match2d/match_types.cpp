#include "pipeline/match2d/match_types.h"

#include <algorithm>
#include <cmath>

namespace pv::match2d {

Expected<void> MatchParams::validate() const {
  auto bad = [](const char* what) { return fail(Errc::kInvalidArgument, what); };
  if (!std::isfinite(angleMin) || !std::isfinite(angleMax) || angleMax <= angleMin)
    return bad("angle range: angle-max must be greater than angle-min");
  if (angleMax - angleMin > 720) return bad("angle range: more than 720 degrees");
  if (!(angleStep >= 0) || angleStep > 90) return bad("angle step: must be in [0, 90] degrees");
  if (!(scaleMin > 0) || !(scaleMax >= scaleMin) || scaleMax > 16)
    return bad("scale range: need 0 < scale-min <= scale-max <= 16");
  if (!(scaleStep >= 0) || scaleStep > 1) return bad("scale step: must be in [0, 1]");
  if (!(minScore >= -1) || minScore > 1) return bad("min score: must be in [-1, 1]");
  if (maxMatches < 1 || maxMatches > 10000) return bad("max matches: must be in [1, 10000]");
  if (!(maxOverlap >= 0) || maxOverlap > 1) return bad("max overlap: must be in [0, 1]");
  if (pyramidLevels < -1 || pyramidLevels > 8) return bad("pyramid levels: must be in [-1, 8]");
  if (!(minContrast >= 0)) return bad("min contrast: must be >= 0");
  if (maxFeatures < 0) return bad("max features: must be >= 0");
  return {};
}

std::vector<Match> suppressOverlaps(std::vector<Match> matches, double minDim,
                                    const MatchParams& params) {
  std::sort(matches.begin(), matches.end(),
            [](const Match& a, const Match& b) { return a.score > b.score; });
  std::vector<Match> kept;
  for (const Match& m : matches) {
    const double radius = (1.0 - params.maxOverlap) * minDim * m.scale;
    const bool overlaps = std::any_of(kept.begin(), kept.end(), [&](const Match& k) {
      return std::hypot(k.x - m.x, k.y - m.y) < radius;
    });
    if (overlaps) continue;
    kept.push_back(m);
    if (static_cast<int>(kept.size()) >= params.maxMatches) break;
  }
  return kept;
}

double parabolaPeak(double fm, double f0, double fp) {
  const double den = fm - 2.0 * f0 + fp;
  if (!(den < 0)) return 0.0;  // not a maximum: keep the sample
  return std::clamp(0.5 * (fm - fp) / den, -0.5, 0.5);
}

}  // namespace pv::match2d
