#pragma once
// Directed rounding of a double to float, for conservative float bounds (k-DOP slabs, leaf boxes):
// the float returned is never on the wrong side of the double.
#include <cmath>
#include <limits>

namespace hc {

// The largest float <= v.
inline float floatAtMost(double v) {
  float f = float(v);
  if (double(f) > v) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
  return f;
}

// The smallest float >= v.
inline float floatAtLeast(double v) {
  float f = float(v);
  if (double(f) < v) f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}

} // namespace hc
