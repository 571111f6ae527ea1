#pragma once
// Angle conventions of the product (DESIGN.md §3): degrees; rz of a model with 180-degree
// symmetry is reported in (-90, 90], otherwise in (-180, 180].

#include <cmath>
#include <numbers>

namespace pv {

constexpr double kPi = std::numbers::pi;
constexpr double deg2rad(double d) { return d * kPi / 180.0; }
constexpr double rad2deg(double r) { return r * 180.0 / kPi; }

// Wraps `deg` into (-period/2, period/2]; period 360 for no symmetry, 180 for a box.
inline double wrapAngleDeg(double deg, double period = 360.0) {
  const double half = period / 2.0;
  double a = std::fmod(deg + half, period);
  if (a < 0) a += period;
  a -= half;  // now in [-half, half)
  if (a <= -half) a += period;
  return a;
}

// Smallest absolute difference between two angles under the given symmetry period.
inline double angleDiffDeg(double a, double b, double period = 360.0) {
  return std::abs(wrapAngleDeg(a - b, period));
}

}  // namespace pv
