#pragma once
// Detections against the truth of a scene (truth.json), as `pickvision eval` scores them.

#include <vector>

#include "config/models.h"
#include "pipeline/scene.h"
#include "pipeline/scene_bundle.h"

namespace pv {

struct TruthTolerance {
  double mm = 5, deg = 1, zMm = 5;  // |xy|, angle under the model's symmetry, |z|
};

struct TruthPair {
  int det = -1, truth = -1;        // indices into the detections and the truth objects
  double dxy = 0, drz = 0, dz = 0;
};

// Greedy matching by distance: pairs of the same model within the tolerance, nearest first,
// each detection and each truth object in one pair at most. A model not in `models` has no
// symmetry (360 degrees). A scene succeeds when every truth object and every detection is in
// a pair.
std::vector<TruthPair> matchToTruth(const std::vector<Detection>& dets, const std::vector<TruthObject>& truth,
                                    const std::vector<ModelConfig>& models, const TruthTolerance& tol);

}  // namespace pv
