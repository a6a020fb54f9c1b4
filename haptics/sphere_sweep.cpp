#include "haptics/sphere_sweep.h"
#include <algorithm>
#include <cmath>

namespace hc {

namespace {

// Smallest root in [0, 1] of |o + t d - centre|^2 = r^2 entering the sphere (t where the
// distance decreases through r).
bool raySphere(const Vec3& o, const Vec3& d, const Vec3& centre, double r, double& t) {
  const Vec3 m = o - centre;
  const double a = d.squaredNorm();
  const double b = m.dot(d);
  const double c = m.squaredNorm() - r * r;
  if (a <= 0 || b >= 0) return false; // not approaching
  const double disc = b * b - a * c;
  if (disc < 0) return false;
  const double root = (-b - std::sqrt(disc)) / a;
  if (root < 0 || root > 1) return false;
  t = root;
  return true;
}

// Segment o + t d against the infinite cylinder of radius r around the line u + s e, accepted
// only where the foot lies on the segment (0 <= s <= 1).
bool rayCapsuleSide(const Vec3& o, const Vec3& d, const Vec3& u, const Vec3& v, double r, double& t) {
  const Vec3 e = v - u;
  const double ee = e.squaredNorm();
  if (ee <= 0) return false;
  const Vec3 m = o - u;
  // Components perpendicular to e.
  const Vec3 dp = d - (d.dot(e) / ee) * e;
  const Vec3 mp = m - (m.dot(e) / ee) * e;
  const double a = dp.squaredNorm();
  const double b = mp.dot(dp);
  const double c = mp.squaredNorm() - r * r;
  if (a <= 0 || b >= 0) return false;
  const double disc = b * b - a * c;
  if (disc < 0) return false;
  const double root = (-b - std::sqrt(disc)) / a;
  if (root < 0 || root > 1) return false;
  const double s = (m + root * d).dot(e) / ee;
  if (s < 0 || s > 1) return false;
  t = root;
  return true;
}

} // namespace

SweepHit sweepSphereTriangle(const Vec3& p, const Vec3& d, double r, const Vec3& a, const Vec3& b,
                             const Vec3& c) {
  SweepHit h;
  // Already touching or overlapping: a hit at t = 0 when moving closer.
  const Vec3 q0 = closestPointOnTriangle(p, a, b, c);
  const Vec3 sep = p - q0;
  const double dist0 = sep.norm();
  if (dist0 <= r) {
    if (dist0 > 0 && sep.dot(d) < 0) {
      h.hit = true;
      h.t = 0;
      h.normal = sep / dist0;
    } else if (dist0 == 0) {
      h.hit = true;
      h.t = 0;
      Vec3 n = (b - a).cross(c - a);
      h.normal = n.norm() > 0 ? Vec3(n.normalized()) : Vec3::UnitZ();
      if (h.normal.dot(d) > 0) h.normal = -h.normal;
    }
    return h;
  }
  if (d.squaredNorm() <= 0) return h;

  double best = 2;
  // Face: the offset plane on p's side.
  const Vec3 nTri = (b - a).cross(c - a); // the triangle's own winding, for the inside test
  Vec3 n = nTri;
  const double nn = n.norm();
  if (nn > 0) {
    n /= nn;
    double sd = n.dot(p - a);
    if (sd < 0) { n = -n; sd = -sd; }
    const double vn = n.dot(d);
    if (vn < 0) {
      const double t = (sd - r) / -vn;
      if (t >= 0 && t <= 1) {
        const Vec3 q = p + t * d - r * n; // contact point on the face plane
        // Inside test by barycentric signs, against the triangle's winding (n may have been
        // flipped toward p: approaching from the back side must be caught as well).
        const Vec3 c0 = (b - a).cross(q - a), c1 = (c - b).cross(q - b), c2 = (a - c).cross(q - c);
        if (c0.dot(nTri) >= 0 && c1.dot(nTri) >= 0 && c2.dot(nTri) >= 0) best = t;
      }
    }
  }
  double t;
  if (best > 1) {
    const Vec3* v[3] = {&a, &b, &c};
    for (int i = 0; i < 3; ++i) {
      if (rayCapsuleSide(p, d, *v[i], *v[(i + 1) % 3], r, t) && t < best) best = t;
      if (raySphere(p, d, *v[i], r, t) && t < best) best = t;
    }
  }
  if (best > 1) return h;
  h.hit = true;
  h.t = best;
  const Vec3 pc = p + best * d;
  const Vec3 q = closestPointOnTriangle(pc, a, b, c);
  const Vec3 s = pc - q;
  const double sn = s.norm();
  h.normal = sn > 0 ? Vec3(s / sn) : Vec3(-d.normalized());
  return h;
}

} // namespace hc
