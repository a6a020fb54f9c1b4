#pragma once
// The point of a triangle closest to a point: one implementation for the proxy (haptics), the
// exact collision queries (model/collision), the strategies and the filters. Pure, no
// allocation. Units mm.
#include "model/core/types.h"

namespace hc {

// The point of triangle (a, b, c) closest to p (Voronoi-region method). Degenerate (zero-area)
// triangles fall back to the nearest of their edges, so the answer is always finite for finite
// input.
Vec3 closestPointOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

} // namespace hc
