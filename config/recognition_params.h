#pragma once
// `extract:` and `position:` of the cell config: top-layer extraction (M1) and precise
// positioning (M2).

namespace pv {

class MapReader;

struct ExtractParams {
  double layerToleranceMm = 40;  // points within this of the top layer belong to it
  double angleStepDeg = 2;       // rotation step of the silhouette templates (coarse search: twice it)
  double minScore = 0.9;         // fraction of the silhouette that must be top layer
  double minBoundary = 0.3;      // fraction of the outline that must lie on layer boundary
  double cellMm = 10;            // cell of the orthographic height map
  int passes = 4;                // greedy passes over the unexplained part of the layer
  int maxCandidates = 64;
  // Lowest height a top layer can have (robot frame): below it lie only the pallet and the
  // floor, and the scene is empty. The default accepts any height.
  double minLayerZMm = -1e6;
};

enum class EdgePolarity { kAny, kBrightFace, kDarkFace };

struct PositionParams {
  double searchMm = 30;        // translation window around each candidate, +- mm
  double searchDeg = 6;        // rotation window around each candidate, +- degrees
  double minScore = 0.6;       // fraction of contour points that must match: true/false
  int dilation = 1;            // edge dilation radius in pixels (of the coarse search level)
  double minContrast = 10;     // gray-level gradient magnitude below which no edge is kept
  double pixelMm = 0;          // top-view resolution; 0: the camera's own at the layer height
  EdgePolarity polarity = EdgePolarity::kBrightFace;  // is the top face brighter or darker than its border
  double maxOverlap = 0.1;     // share of a face that may overlap a better detection
  bool oneModelPerLayer = true;  // a layer holds one model: the one that explains it best
  int threads = 0;             // candidates positioned in parallel; 0: OpenCV's thread count
};

ExtractParams parseExtractParams(const MapReader& m);
PositionParams parsePositionParams(const MapReader& m);

}  // namespace pv
