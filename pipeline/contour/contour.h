#pragma once
// Gradient-direction contour matching (DESIGN.md §1 step 4), the kernels shared by the
// precise positioning of the depalletizer and by the 2-D shape matcher.
//
// Conventions, once for the whole library:
// - Images are row-major, x to the right, y down, pixel centres at integer coordinates.
// - A direction code is the gradient direction (towards brighter) quantized into 8 codes of
//   45 degrees: code c covers atan2(gy, gx) in [c*45 - 22.5, c*45 + 22.5) degrees, measured
//   in the image frame (so +90 degrees points down the image). An edge image stores, per
//   pixel, a bit set: bit c (codeBit(c)) set when an edge of code c lies there; 0 = no edge.
// - A contour template is the 1-D list (I_k, J_k, G_k) of the seed paper: points relative to
//   the template's reference point, each with its gradient direction. A pose (x, y, angle)
//   puts template point (I, J) at (x + I cos a - J sin a, y + I sin a + J cos a) — equation
//   (2) of the seed paper. In the image frame (y down) a positive angle turns clockwise on
//   screen; a caller with the OpenCV getRotationMatrix2D convention negates it.
// - Kernels allocate only into the output Mats/vectors they are given (which are reused once
//   sized), start no threads and log nothing. Every fast kernel has a plain `...Ref` twin,
//   the oracle of the tests.

#include <cstdint>
#include <span>
#include <vector>

#include <opencv2/core.hpp>

namespace pv::contour {

constexpr int kDirections = 8;

inline constexpr std::uint8_t codeBit(int code) { return static_cast<std::uint8_t>(1u << (code & 7)); }

// Direction code 0..7 of a gradient vector (image frame). Exact and branch-based, so the
// fast and reference paths agree bit for bit.
int directionCode(float gx, float gy);

// Direction code of an angle in degrees (image frame), any range.
int directionCodeOfAngle(double deg);

// Which edge codes count as "similar" to a template code (the delta of the similarity S).
struct MatchRule {
  int codeTolerance = 1;        // also accept codes this many steps away (0..3)
  bool ignorePolarity = false;  // also accept the opposite direction (dark/bright unknown)
  std::uint8_t accept(int code) const;  // bit set of the accepted edge codes
};

// Edge image. Sobel 3x3 gradients (CV_32F, written into gx/gy) of an 8- or 16-bit mono image;
// a pixel is an edge when |g| >= minMagnitude and, with `thin`, |g| is a local maximum across
// the edge (along its quantized direction). The 1-pixel image border is never an edge.
// codes: CV_8U, codeBit(direction) at edges, 0 elsewhere.
void computeEdgeCodes(const cv::Mat& gray, float minMagnitude, bool thin, cv::Mat& gx, cv::Mat& gy,
                      cv::Mat& codes);
// The two halves of computeEdgeCodes, for a caller that looks at the gradients before it
// chooses the threshold: the Sobel gradients, then the codes from them.
void sobelGradients(const cv::Mat& gray, cv::Mat& gx, cv::Mat& gy);
void edgeCodesFromGradients(const cv::Mat& gx, const cv::Mat& gy, float minMagnitude, bool thin, cv::Mat& codes);
void computeEdgeCodesRef(const cv::Mat& gray, float minMagnitude, bool thin, cv::Mat& gx, cv::Mat& gy,
                         cv::Mat& codes);

// Dilation of a code image: out(x, y) = OR of in over the (2r+1)x(2r+1) square around (x, y)
// (pixels outside the image contribute nothing). r = 0 copies.
void dilateCodes(const cv::Mat& codes, int radius, cv::Mat& out);
void dilateCodesRef(const cv::Mat& codes, int radius, cv::Mat& out);

// One template point: position relative to the reference point and the gradient direction
// (unit vector nx, ny and its code) that an edge there must have.
struct ContourPoint {
  float x = 0, y = 0;
  float nx = 1, ny = 0;
  int code = 0;
};

// Outline of a w x h rectangle centred on the origin, points every `spacing` (corners left
// out by `cornerGap` on each side, where the gradient direction is ill-defined), gradient
// pointing outward (a face darker than its surroundings; use MatchRule::ignorePolarity or
// flip for the other case).
void rectangleTemplate(double w, double h, double spacing, double cornerGap, std::vector<ContourPoint>& out);

// A template point placed at one rotation/scale: integer offset from the reference pixel and
// its rotated direction code.
struct PlacedPoint {
  int dx = 0, dy = 0;
  int code = 0;
};

// std::lround for the pixel offsets of the kernels (halves away from zero), without its
// library call: the same integer for every |v| < 2^31 but the few doubles just below a half.
inline int roundHalfAway(double v) { return v >= 0 ? static_cast<int>(v + 0.5) : -static_cast<int>(0.5 - v); }

// Rotates (equation (2)) and scales the template, rounds offsets to the nearest pixel.
void placeTemplate(std::span<const ContourPoint> tmpl, double angleDeg, double scale, std::vector<PlacedPoint>& out);

// Response planes of a dilated code image for a rule: plane c (rows c*H .. c*H+H-1 of the
// CV_8U output, H = image rows) is 1 where the pixel holds a code the rule accepts for c.
// With `extents`, also the columns [first, end) that hold the ones of every plane row, at
// 2 * row and 2 * row + 1 (first == end for a row of zeros); it only grows.
void computeResponses(const cv::Mat& dilated, const MatchRule& rule, cv::Mat& responses,
                      std::vector<int>* extents = nullptr);

// S at one placement: number of points whose pixel (x + dx, y + dy) holds an accepted code;
// points outside the image count 0. The definition, used as the oracle.
int similarityRef(const cv::Mat& dilated, const MatchRule& rule, std::span<const PlacedPoint> pts, int x, int y);

// S for every reference pixel of `window` (clipped to nothing; the window may reach outside
// the image): out is CV_16U window.height x window.width, out(r, c) = S at
// (window.x + c, window.y + r). Fast path over response planes; at most 65535 points. With
// the extents of computeResponses, each point adds only the part of its row that holds ones
// (on sparse edge images most of the work).
void similarityMap(const cv::Mat& responses, int imageRows, std::span<const PlacedPoint> pts, cv::Rect window,
                   cv::Mat& out, std::span<const int> extents = {});
// A window at most this wide is summed this many columns at a time: a point whose run of that
// many columns lies inside the planes takes the fast path.
constexpr int kNarrowMapColumns = 32;
void similarityMapRef(const cv::Mat& dilated, const MatchRule& rule, std::span<const PlacedPoint> pts,
                      cv::Rect window, cv::Mat& out);

// Bilinear sample of a CV_32F image at (x, y); false outside the interpolable area (the last
// row and column have no right/lower neighbour).
inline bool bilinear(const cv::Mat& m, double x, double y, double& v) {
  if (!(x >= 0 && y >= 0 && x < m.cols - 1 && y < m.rows - 1)) return false;
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double fx = x - x0, fy = y - y0;
  const float* r0 = m.ptr<float>(y0) + x0;
  const float* r1 = m.ptr<float>(y0 + 1) + x0;
  v = (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
  return true;
}

// The bilinear samples of two images of one size at (x, y), as bilinear() gives them: the
// weights are found once (a gradient's two components).
inline bool bilinear2(const cv::Mat& a, const cv::Mat& b, double x, double y, double& va, double& vb) {
  if (!(x >= 0 && y >= 0 && x < a.cols - 1 && y < a.rows - 1)) return false;
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double fx = x - x0, fy = y - y0, gx = 1 - fx, gy = 1 - fy;
  const float* a0 = a.ptr<float>(y0) + x0;
  const float* a1 = a.ptr<float>(y0 + 1) + x0;
  const float* b0 = b.ptr<float>(y0) + x0;
  const float* b1 = b.ptr<float>(y0 + 1) + x0;
  va = gy * (gx * a0[0] + fx * a0[1]) + fy * (gx * a1[0] + fx * a1[1]);
  vb = gy * (gx * b0[0] + fx * b0[1]) + fy * (gx * b1[0] + fx * b1[1]);
  return true;
}

// Sub-sample peak of three samples f(-1), f(0), f(1) with f(0) the maximum: the vertex of the
// parabola through them, in [-0.5, 0.5]; 0 for a flat top.
double parabolicPeak(double fm, double f0, double fp);

// Least-squares fit of a template to the edges of an image (sub-pixel, sub-degree).
struct Pose2 {
  double x = 0, y = 0, angleDeg = 0;
};

struct FitParams {
  double searchPx = 3;        // look for the edge this far along each point's normal
  float minMagnitude = 10;    // weakest gradient that counts as an edge
  bool ignorePolarity = false;
  double huberPx = 0.7;       // residuals beyond this are down-weighted (labels, tape)
  int iterations = 6;
  bool fitSize = false;       // also fit a size factor per template axis (x, y): box tolerances
};

struct FitResult {
  Pose2 pose;
  double sizeX = 1, sizeY = 1;  // fitted size factors (1 unless FitParams::fitSize)
  int inliers = 0;            // points that found an edge within 1 px after the fit
  double rmsPx = 0;           // RMS residual of those points
};

// Signed distance (pixels) along the unit normal (nx, ny) from (qx, qy) to the edge of the
// expected direction within params.searchPx (at most 16 px): of the gradient maxima nearly as
// strong as the strongest, the one nearest (qx, qy), with a parabolic sub-pixel position; NaN
// when there is none. The edge search of fitToEdges, for fits of other pose models.
double findEdge(const cv::Mat& gx, const cv::Mat& gy, double qx, double qy, double nx, double ny,
                const FitParams& params);

// Point-to-edge fit: for every template point, the strongest gradient maximum along its
// normal (bilinear samples, parabolic sub-pixel position, direction within 45 degrees) within
// searchPx; then Gauss-Newton on (x, y, angle) with Huber weights. gx, gy: gradients as from
// computeEdgeCodes; the template is scaled by `scale` about its reference point (and by the
// fitted per-axis factors with fitSize).
FitResult fitToEdges(const cv::Mat& gx, const cv::Mat& gy, std::span<const ContourPoint> tmpl, Pose2 start,
                     double scale, const FitParams& params);

}  // namespace pv::contour
