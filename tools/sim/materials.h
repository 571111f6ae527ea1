#pragma once
// Surface looks: shared noise textures (cardboard mottle, wood grain, concrete), the printed
// top faces of boxes (tape, flap seam, labels with text and bar codes, brand print) and the
// projector's random-dot slide.

#include <cstdint>

#include <opencv2/core.hpp>

#include "tools/sim/rng.h"
#include "tools/sim/sim_scene.h"

namespace pv::sim {

// Zero-mean, unit-variance noise textures, sampled with wrap-around (1 texel per mm).
struct TextureBank {
  cv::Mat mottle;    // CV_32F 1280x1024, cardboard blotches and fibres
  cv::Mat grain;     // CV_32F 256x2048, wood grain along the columns (x)
  cv::Mat concrete;  // CV_32F 1024x1024

  static TextureBank create(std::uint64_t seed);
};

// Bilinear sample at texel coordinates (x, y), wrapping around the edges.
float sampleWrap(const cv::Mat& tex, double x, double y);
// Bilinear sample of a CV_8U texture at texel coordinates, clamped at the edges; value / 255.
float sampleClamp8(const cv::Mat& tex, double x, double y);

// What the boxes of one scene have printed on them (one shipment: the same print on all).
struct PrintStyle {
  bool tape = true;
  float tapeWidthMm = 50;
  float tapeAlbedo = 0.5f;
  double labelChance = 0.75;
  bool brandPrint = true;
  int brandWord = 0;
  float inkAlbedo = 0.22f;
  bool arrows = false;

  static PrintStyle random(Rng& rng);
};

// The top face of `box` as an albedo texture (CV_8U x 255, 1 texel per mm).
cv::Mat paintTopFace(const SimBox& box, const PrintStyle& style, const TextureBank& bank, Rng& rng);

// The projector slide: cells.width x cells.height binary random dots (CV_8U, 0 or 255), about
// half of them lit, independent from cell to cell, so that every window is unique.
cv::Mat randomDotPattern(cv::Size cells, std::uint64_t seed);

}  // namespace pv::sim
