#include "tools/sim/materials.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include <opencv2/imgproc.hpp>

namespace pv::sim {
namespace {

cv::Mat hashNoise(cv::Size size, std::uint64_t seed) {
  cv::Mat m(size, CV_32F);
  for (int y = 0; y < size.height; ++y) {
    float* row = m.ptr<float>(y);
    for (int x = 0; x < size.width; ++x)
      row[x] = static_cast<float>(unitFromBits(hash64(seed, static_cast<std::uint64_t>(y) * size.width + x)) - 0.5);
  }
  return m;
}

// Gaussian-smoothed noise that tiles seamlessly, normalized to zero mean and unit variance.
// Wide blurs are computed on a coarser grid and interpolated up: the same look, a fraction
// of the work.
cv::Mat smoothNoise(cv::Size size, std::uint64_t seed, double sigmaX, double sigmaY) {
  auto factor = [](double sigma, int n) {  // a power of two dividing n, at most sigma / 2
    int f = 8;
    while (f > 1 && (f > sigma / 2 || n % f != 0)) f /= 2;
    return f;
  };
  const int fx = factor(sigmaX, size.width), fy = factor(sigmaY, size.height);
  const cv::Size coarse(size.width / fx, size.height / fy);
  const double sx = sigmaX / fx, sy = sigmaY / fy;
  const cv::Mat raw = hashNoise(coarse, seed);
  const int bx = std::min(coarse.width - 1, static_cast<int>(std::ceil(3 * sx)) + 2);
  const int by = std::min(coarse.height - 1, static_cast<int>(std::ceil(3 * sy)) + 2);
  cv::Mat padded, blurred, out;
  cv::copyMakeBorder(raw, padded, by, by, bx, bx, cv::BORDER_WRAP);
  cv::GaussianBlur(padded, blurred, cv::Size(0, 0), sx, sy, cv::BORDER_REFLECT);
  if (fx == 1 && fy == 1) {
    out = blurred(cv::Rect(bx, by, size.width, size.height)).clone();
  } else {
    // Interpolate with the wrapped border in place so that the result tiles too.
    cv::Mat up;
    cv::resize(blurred, up, cv::Size(padded.cols * fx, padded.rows * fy), 0, 0, cv::INTER_CUBIC);
    out = up(cv::Rect(bx * fx, by * fy, size.width, size.height)).clone();
  }
  cv::Scalar mean, sd;
  cv::meanStdDev(out, mean, sd);
  out = (out - mean[0]) / std::max(1e-9, sd[0]);
  return out;
}

const std::array<const char*, 8> kBrandWords = {"NORDPACK", "FRAGILE", "KARTON 42", "EXPRESS",
                                                "ACME PARTS", "HANDLE WITH CARE", "LOGISTA", "AGRO FRESH"};

std::string randomText(Rng& rng, int len) {
  static const char kChars[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789 -/";
  std::string s;
  for (int i = 0; i < len; ++i) s += kChars[rng.uniformInt(0, static_cast<int>(sizeof(kChars)) - 2)];
  return s;
}

void paintLabel(cv::Mat& tex, Rng& rng) {
  const int lw = std::min(tex.cols - 40, rng.uniformInt(90, 150));
  const int lh = std::min(tex.rows - 40, rng.uniformInt(60, 100));
  if (lw < 50 || lh < 35) return;
  const int x0 = rng.uniformInt(20, tex.cols - 20 - lw), y0 = rng.uniformInt(20, tex.rows - 20 - lh);
  const cv::Rect r(x0, y0, lw, lh);
  tex(r).setTo(static_cast<int>(rng.uniform(208, 228)));
  const int ink = static_cast<int>(rng.uniform(20, 45));
  int y = y0 + 12;
  for (int line = 0; line < 3 && y < y0 + lh - 30; ++line, y += 11)
    cv::putText(tex, randomText(rng, rng.uniformInt(6, 14)), {x0 + 5, y}, cv::FONT_HERSHEY_PLAIN, 0.7, ink, 1,
                cv::LINE_AA);
  // Bar code along the bottom of the label.
  int x = x0 + 6;
  const int yb0 = y0 + lh - 26, yb1 = y0 + lh - 6;
  while (x < x0 + lw - 8) {
    const int w = rng.uniformInt(1, 3);
    if (rng.chance(0.55)) cv::rectangle(tex, cv::Rect(x, yb0, w, yb1 - yb0), ink, cv::FILLED);
    x += w;
  }
}

void paintBrand(cv::Mat& tex, const PrintStyle& s, double yLo, double yHi, Rng& rng) {
  const std::string word = kBrandWords[s.brandWord % kBrandWords.size()];
  const int thickness = tex.cols > 350 ? 3 : 2;
  int base = 0;
  const cv::Size unit = cv::getTextSize(word, cv::FONT_HERSHEY_DUPLEX, 1.0, thickness, &base);
  const double scale = std::min(0.5 * tex.cols / unit.width, 0.5 * (yHi - yLo) / unit.height);
  if (scale < 0.3) return;
  const cv::Size sz = cv::getTextSize(word, cv::FONT_HERSHEY_DUPLEX, scale, thickness, &base);
  const int x = static_cast<int>(rng.uniform(0.1, 0.9) * (tex.cols - sz.width));
  const int y = static_cast<int>((yLo + yHi) / 2 + sz.height / 2.0);
  cv::putText(tex, word, {x, y}, cv::FONT_HERSHEY_DUPLEX, scale, static_cast<int>(s.inkAlbedo * 255), thickness,
              cv::LINE_AA);
  if (s.arrows) {
    const int ax = tex.cols - 40, ay = static_cast<int>(yLo + 10), len = static_cast<int>((yHi - yLo) * 0.6);
    if (ax > x + sz.width && len > 20)
      cv::arrowedLine(tex, {ax, ay + len}, {ax, ay}, static_cast<int>(s.inkAlbedo * 255), 3, cv::LINE_AA, 0, 0.3);
  }
}

}  // namespace

TextureBank TextureBank::create(std::uint64_t seed) {
  TextureBank b;
  const cv::Mat blotch = smoothNoise({1280, 1024}, hash64(seed, 1), 14, 14);
  const cv::Mat fibre = smoothNoise({1280, 1024}, hash64(seed, 2), 0.8, 0.8);
  b.mottle = (blotch + 0.5 * fibre) / std::sqrt(1.25);
  b.grain = smoothNoise({2048, 256}, hash64(seed, 3), 60, 1.2);
  const cv::Mat coarse = smoothNoise({1024, 1024}, hash64(seed, 4), 20, 20);
  const cv::Mat fine = smoothNoise({1024, 1024}, hash64(seed, 5), 1.0, 1.0);
  b.concrete = (coarse + 0.8 * fine) / std::sqrt(1.64);
  return b;
}

float sampleWrap(const cv::Mat& tex, double x, double y) {
  const double fx = std::floor(x), fy = std::floor(y);
  const float ax = static_cast<float>(x - fx), ay = static_cast<float>(y - fy);
  int x0 = static_cast<int>(fx) % tex.cols, y0 = static_cast<int>(fy) % tex.rows;
  if (x0 < 0) x0 += tex.cols;
  if (y0 < 0) y0 += tex.rows;
  const int x1 = x0 + 1 == tex.cols ? 0 : x0 + 1, y1 = y0 + 1 == tex.rows ? 0 : y0 + 1;
  const float* r0 = tex.ptr<float>(y0);
  const float* r1 = tex.ptr<float>(y1);
  return (1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x1]) + ay * ((1 - ax) * r1[x0] + ax * r1[x1]);
}

float sampleClamp8(const cv::Mat& tex, double x, double y) {
  x = std::clamp(x, 0.0, tex.cols - 1.0);
  y = std::clamp(y, 0.0, tex.rows - 1.0);
  const int x0 = std::min(static_cast<int>(x), tex.cols - 2 < 0 ? 0 : tex.cols - 2);
  const int y0 = std::min(static_cast<int>(y), tex.rows - 2 < 0 ? 0 : tex.rows - 2);
  const int x1 = std::min(x0 + 1, tex.cols - 1), y1 = std::min(y0 + 1, tex.rows - 1);
  const float ax = static_cast<float>(x - x0), ay = static_cast<float>(y - y0);
  const std::uint8_t* r0 = tex.ptr<std::uint8_t>(y0);
  const std::uint8_t* r1 = tex.ptr<std::uint8_t>(y1);
  const float v = (1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x1]) + ay * ((1 - ax) * r1[x0] + ax * r1[x1]);
  return v * (1.0f / 255.0f);
}

PrintStyle PrintStyle::random(Rng& rng) {
  PrintStyle s;
  s.tape = rng.chance(0.7);
  s.tapeWidthMm = static_cast<float>(rng.chance(0.5) ? 48 : rng.uniform(38, 75));
  s.tapeAlbedo = static_cast<float>(rng.chance(0.6) ? rng.uniform(0.45, 0.6) : rng.uniform(0.7, 0.85));
  s.labelChance = rng.uniform(0.4, 0.95);
  s.brandPrint = rng.chance(0.65);
  s.brandWord = rng.uniformInt(0, static_cast<int>(kBrandWords.size()) - 1);
  s.inkAlbedo = static_cast<float>(rng.uniform(0.12, 0.35));
  s.arrows = rng.chance(0.4);
  return s;
}

cv::Mat paintTopFace(const SimBox& box, const PrintStyle& style, const TextureBank& bank, Rng& rng) {
  const int cols = static_cast<int>(std::ceil(box.solid.size[0])), rows = static_cast<int>(std::ceil(box.solid.size[1]));
  cv::Mat tex;
  // A window of the shared mottle (the bank is larger than any box that fits the pallet).
  const int ox = static_cast<int>(box.noiseOffset.x) % std::max(1, bank.mottle.cols - cols + 1);
  const int oy = static_cast<int>(box.noiseOffset.y) % std::max(1, bank.mottle.rows - rows + 1);
  const cv::Rect window(ox, oy, std::min(cols, bank.mottle.cols), std::min(rows, bank.mottle.rows));
  bank.mottle(window).convertTo(tex, CV_8U, 255.0 * box.albedo * 0.035, 255.0 * box.albedo);
  if (tex.size() != cv::Size(cols, rows)) cv::resize(tex, tex, cv::Size(cols, rows));
  const double mid = box.solid.size[1] / 2;
  // The flaps meet along the length axis; the seam shows as a thin dark line.
  cv::line(tex, {0, static_cast<int>(mid)}, {cols - 1, static_cast<int>(mid)},
           static_cast<int>(255 * box.albedo * 0.55), 2, cv::LINE_AA);
  double freeLo = 0, freeHi = mid;  // a band of the face left for the brand print
  if (style.tape) {
    const int y0 = static_cast<int>(std::round(mid - style.tapeWidthMm / 2)), y1 = static_cast<int>(std::round(mid + style.tapeWidthMm / 2));
    for (int j = std::max(0, y0); j < std::min(rows, y1); ++j) {
      auto* row = tex.ptr<std::uint8_t>(j);
      for (int i = 0; i < cols; ++i)
        row[i] = cv::saturate_cast<std::uint8_t>(255 * style.tapeAlbedo + 0.75 * (row[i] - 255 * box.albedo));
    }
    freeHi = mid - style.tapeWidthMm / 2;
  }
  if (rng.chance(0.5)) {  // the print sits on either half of the face
    const double lo = rows - freeHi, hi = rows - freeLo;
    freeLo = lo;
    freeHi = hi;
  }
  if (style.brandPrint && freeHi - freeLo > 50) paintBrand(tex, style, freeLo + 10, freeHi - 10, rng);
  if (rng.chance(style.labelChance)) paintLabel(tex, rng);
  return tex;
}

cv::Mat randomDotPattern(cv::Size cells, std::uint64_t seed) {
  cv::Mat p(cells, CV_8U);
  for (int y = 0; y < cells.height; ++y) {
    auto* row = p.ptr<std::uint8_t>(y);
    for (int x = 0; x < cells.width; ++x)
      row[x] = unitFromBits(hash64(seed, static_cast<std::uint64_t>(y) * cells.width + x)) < 0.5 ? 0 : 255;
  }
  return p;
}

}  // namespace pv::sim
