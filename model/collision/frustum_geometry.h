#pragma once
// Exact geometry of a capped cone frustum (or cylinder) against points and triangles: the
// building block of the exact collision, gouge and marking queries.
//
// Frame: the frustum runs along the unit axis a from c0 (h = 0) to h = len, radius r0 at h = 0
// and r1 at h = len. h is the axial coordinate (p - c0).a, rho the distance from the axis line.
// The signed distance sdf(p) is the Euclidean distance to the solid outside and minus the
// distance to its boundary inside; it is convex in p because the frustum is convex.
#include "model/core/types.h"
#include "model/geom/closest_point.h"

namespace hc::geom {

struct Frustum {
  Vec3 c0 = Vec3::Zero();
  Vec3 a = Vec3::UnitZ();
  double len = 0;
  double r0 = 0, r1 = 0;
};

// Signed distance of p to f; q (if given) receives the closest point of the frustum's boundary.
double frustumSdf(const Frustum& f, const Vec3& p, Vec3* q = nullptr);

// Support point of f in direction w (the point of f maximising w.x).
Vec3 frustumSupport(const Frustum& f, const Vec3& w);

// Minimum of sdf over the triangle (v0, v1, v2), exactly (closed forms for the intersection and
// the penetration; the 1-D convex minimisation along edges converges to ~1e-12 mm).
// Only values below `cutoff` are resolved: when the minimum is >= cutoff, the result may be any
// value >= cutoff. pointOnTri/pointOnTool receive the closest (or deepest) pair.
struct TriangleSdf {
  double value = kInf;
  Vec3 pointOnTri = Vec3::Zero();
  Vec3 pointOnTool = Vec3::Zero();
};
// boolOnly: only the sign is meaningful (value < 0: the triangle meets the frustum's interior).
// Intersecting triangles whose depth cannot reach below cutoff get a value >= cutoff unrefined.
TriangleSdf triangleSdf(const Frustum& f, const Vec3& v0, const Vec3& v1, const Vec3& v2,
                        double cutoff = kInf, bool boolOnly = false);

// Closest point of a triangle to p: model/geom/closest_point.h.
using hc::closestPointOnTriangle;

// Distance between the segment [s0, s1] and the triangle (a, b, c) (0 when they meet).
double segmentTriangleDistance(const Vec3& s0, const Vec3& s1, const Vec3& a, const Vec3& b, const Vec3& c);

// Distance from p to the segment [s0, s1].
double pointSegmentDistance(const Vec3& p, const Vec3& s0, const Vec3& s1);

} // namespace hc::geom
