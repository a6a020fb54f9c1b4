#include "model/collision/frustum_geometry.h"
#include <algorithm>
#include <cmath>

namespace hc::geom {

namespace {

// Any unit vector perpendicular to the unit vector a.
Vec3 anyPerpendicular(const Vec3& a) {
  const Vec3 t = std::abs(a.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  return a.cross(t).normalized();
}

// 2-D closest point on segment (ax, ay)-(bx, by) to (px, py); returns squared distance.
double closest2d(double px, double py, double ax, double ay, double bx, double by, double& qx, double& qy) {
  const double dx = bx - ax, dy = by - ay;
  const double l2 = dx * dx + dy * dy;
  double t = l2 > 0 ? ((px - ax) * dx + (py - ay) * dy) / l2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  qx = ax + t * dx;
  qy = ay + t * dy;
  return (px - qx) * (px - qx) + (py - qy) * (py - qy);
}

// The region {lo <= h <= hi, rho <= r0 + k h} of a frustum frame (a shrunk frustum).
struct ConeRegion {
  Vec3 c0;
  Vec3 a;
  double lo, hi, r0, k;
};

// Minimum over the triangle of g(p) = rho(p) - (r0 + k h(p)), taken over the part of the
// triangle inside the slab lo <= h <= hi (kInf if that part is empty), with its witness point.
// g is convex, so the minimum lies at a vertex of the clipped polygon, on one of its edges (a
// closed-form stationary point), or at the axis' piercing point.
double minConeG(const ConeRegion& c, const Vec3* tri, const Vec3& normal, Vec3& witness) {
  if (c.lo > c.hi) return kInf;
  // Clip to the slab (Sutherland-Hodgman against two planes).
  Vec3 bufA[8], bufB[8];
  double hA[8], hB[8];
  int nA = 0;
  for (int i = 0; i < 3; ++i) {
    bufA[i] = tri[i];
    hA[i] = (tri[i] - c.c0).dot(c.a);
  }
  nA = 3;
  int nB = 0;
  for (int i = 0; i < nA; ++i) {
    const int j = (i + 1) % nA;
    const bool inI = hA[i] >= c.lo, inJ = hA[j] >= c.lo;
    if (inI) { bufB[nB] = bufA[i]; hB[nB++] = hA[i]; }
    if (inI != inJ) {
      const double t = (c.lo - hA[i]) / (hA[j] - hA[i]);
      bufB[nB] = bufA[i] + t * (bufA[j] - bufA[i]);
      hB[nB++] = c.lo;
    }
  }
  nA = 0;
  for (int i = 0; i < nB; ++i) {
    const int j = (i + 1) % nB;
    const bool inI = hB[i] <= c.hi, inJ = hB[j] <= c.hi;
    if (inI) { bufA[nA] = bufB[i]; hA[nA++] = hB[i]; }
    if (inI != inJ) {
      const double t = (c.hi - hB[i]) / (hB[j] - hB[i]);
      bufA[nA] = bufB[i] + t * (bufB[j] - bufB[i]);
      hA[nA++] = c.hi;
    }
  }
  if (nA == 0) return kInf;
  double best = kInf;
  // Vertices and edges.
  for (int i = 0; i < nA; ++i) {
    const Vec3& v = bufA[i];
    const Vec3 uv = (v - c.c0) - hA[i] * c.a;
    const double gv = uv.norm() - (c.r0 + c.k * hA[i]);
    if (gv < best) { best = gv; witness = v; }
    const int j = (i + 1) % nA;
    if (nA < 2) break;
    const Vec3 d = bufA[j] - v;
    const double hd = hA[j] - hA[i];
    const Vec3 ud = d - hd * c.a;
    const double A = ud.squaredNorm();
    if (!(A > 1e-300)) continue; // rho constant along the edge: g is linear, ends suffice
    const double B = 2.0 * uv.dot(ud), C = uv.squaredNorm();
    const double n = c.k * hd, m = c.r0 + c.k * hA[i];
    // Stationary points of sqrt(At^2+Bt+C) - (m + n t): (2At+B)^2 = 4 n^2 (At^2+Bt+C).
    double roots[2];
    int nr = 0;
    const double D = A - n * n;
    if (std::abs(D) < 1e-14 * A) {
      // 4AB(D)t... degenerate: linear equation B^2 - 4n^2 C + 4B D t = 0 with D ~ 0.
      // Fall back to the unconstrained minimiser of rho (t = -B/2A).
      roots[nr++] = -B / (2.0 * A);
    } else {
      const double p = B / A, q = (B * B - 4.0 * n * n * C) / (4.0 * A * D);
      const double disc = 0.25 * p * p - q;
      if (disc >= 0) {
        const double s = std::sqrt(disc);
        roots[nr++] = -0.5 * p - s;
        roots[nr++] = -0.5 * p + s;
      } else {
        roots[nr++] = -0.5 * p;
      }
    }
    for (int r = 0; r < nr; ++r) {
      const double t = roots[r];
      if (!(t > 0 && t < 1)) continue;
      const double g = std::sqrt(std::max(0.0, (A * t + B) * t + C)) - (m + n * t);
      if (g < best) { best = g; witness = v + t * d; }
    }
  }
  // The axis' piercing point.
  const double an = c.a.dot(normal);
  if (std::abs(an) > 1e-12) {
    const double s = (tri[0] - c.c0).dot(normal) / an;
    if (s >= c.lo && s <= c.hi) {
      const Vec3 x = c.c0 + s * c.a;
      // Inside the triangle? (same-side tests against the unnormalised normal)
      const Vec3 e0 = tri[1] - tri[0], e1 = tri[2] - tri[1], e2 = tri[0] - tri[2];
      const double s0 = e0.cross(x - tri[0]).dot(normal);
      const double s1 = e1.cross(x - tri[1]).dot(normal);
      const double s2 = e2.cross(x - tri[2]).dot(normal);
      if ((s0 >= 0 && s1 >= 0 && s2 >= 0) || (s0 <= 0 && s1 <= 0 && s2 <= 0)) {
        const double g = -(c.r0 + c.k * s);
        if (g < best) { best = g; witness = x; }
      }
    }
  }
  return best;
}

// Minimum over t in [0,1] of the distance from p0 + t d to the frustum (which the segment does
// not meet): the derivative is monotone, so a safeguarded regula falsi finds its root.
double edgeDistance(const Frustum& f, const Vec3& p0, const Vec3& d, Vec3& onEdge, Vec3& onTool) {
  auto deriv = [&](double t, double& dist, Vec3& p, Vec3& q) {
    p = p0 + t * d;
    dist = frustumSdf(f, p, &q);
    const Vec3 w = p - q;
    const double wn = w.norm();
    return wn > 0 ? w.dot(d) / wn : 0.0;
  };
  double da, db, ta = 0, tb = 1;
  Vec3 pa, qa, pb, qb;
  double fa = deriv(0, da, pa, qa);
  if (fa >= 0) { onEdge = pa; onTool = qa; return da; }
  double fb = deriv(1, db, pb, qb);
  if (fb <= 0) { onEdge = pb; onTool = qb; return db; }
  double bestD = std::min(da, db);
  onEdge = da < db ? pa : pb;
  onTool = da < db ? qa : qb;
  int side = 0;
  for (int it = 0; it < 80 && tb - ta > 1e-13; ++it) {
    double t = tb - fb * (tb - ta) / (fb - fa);
    if (!(t > ta && t < tb)) t = 0.5 * (ta + tb);
    double dt;
    Vec3 pt, qt;
    const double ft = deriv(t, dt, pt, qt);
    if (dt < bestD) { bestD = dt; onEdge = pt; onTool = qt; }
    if (ft == 0) break;
    if (ft < 0) {
      ta = t; fa = ft;
      if (side == -1) fb *= 0.5;
      side = -1;
    } else {
      tb = t; fb = ft;
      if (side == 1) fa *= 0.5;
      side = 1;
    }
  }
  return bestD;
}

} // namespace

namespace {

// Squared distance between the segments [p1, q1] and [p2, q2] (clamped closest parameters).
double segmentSegmentDistance2(const Vec3& p1, const Vec3& q1, const Vec3& p2, const Vec3& q2) {
  const Vec3 d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0, t = 0;
  if (a <= 1e-300 && e <= 1e-300) return r.squaredNorm();
  if (a <= 1e-300) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= 1e-300) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > 0 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return ((p1 + s * d1) - (p2 + t * d2)).squaredNorm();
}

} // namespace

double segmentTriangleDistance(const Vec3& s0, const Vec3& s1, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 n = (b - a).cross(c - a);
  const double d0 = n.dot(s0 - a), d1 = n.dot(s1 - a);
  if ((d0 <= 0 && d1 >= 0) || (d0 >= 0 && d1 <= 0)) {
    // The segment reaches the plane: does it pierce the triangle?
    const double den = d0 - d1;
    const Vec3 x = den != 0 ? Vec3(s0 + (d0 / den) * (s1 - s0)) : s0;
    const double e0 = (b - a).cross(x - a).dot(n), e1 = (c - b).cross(x - b).dot(n), e2 = (a - c).cross(x - c).dot(n);
    if (den != 0 && e0 >= 0 && e1 >= 0 && e2 >= 0) return 0.0;
  }
  double best = std::min((closestPointOnTriangle(s0, a, b, c) - s0).squaredNorm(),
                         (closestPointOnTriangle(s1, a, b, c) - s1).squaredNorm());
  best = std::min(best, segmentSegmentDistance2(s0, s1, a, b));
  best = std::min(best, segmentSegmentDistance2(s0, s1, b, c));
  best = std::min(best, segmentSegmentDistance2(s0, s1, c, a));
  return std::sqrt(best);
}

double pointSegmentDistance(const Vec3& p, const Vec3& s0, const Vec3& s1) {
  const Vec3 d = s1 - s0;
  const double l2 = d.squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - s0).dot(d) / l2, 0.0, 1.0) : 0.0;
  return (p - (s0 + t * d)).norm();
}

double frustumSdf(const Frustum& f, const Vec3& p, Vec3* q) {
  const Vec3 w = p - f.c0;
  const double h = w.dot(f.a);
  const Vec3 radial = w - h * f.a;
  const double rho = radial.norm();
  const double len = f.len;
  const double k = len > 0 ? (f.r1 - f.r0) / len : 0.0;
  double qh, qr, value;
  const double rh = f.r0 + k * h;
  if (h >= 0 && h <= len && rho <= rh) {
    const double dB = h, dT = len - h;
    const double sk = std::sqrt(1.0 + k * k);
    const double dS = (rh - rho) / sk;
    if (dS <= dB && dS <= dT) {
      value = -dS;
      // Foot on the side line, moving outward along its normal (-k, 1)/sk.
      qh = h - k * dS / sk;
      qr = rho + dS / sk;
    } else if (dB <= dT) {
      value = -dB; qh = 0; qr = rho;
    } else {
      value = -dT; qh = len; qr = rho;
    }
  } else {
    double bx = 0, by = 0, best = kInf, x = 0, y = 0;
    double d2 = closest2d(h, rho, 0, 0, 0, f.r0, x, y);
    if (d2 < best) { best = d2; bx = x; by = y; }
    d2 = closest2d(h, rho, 0, f.r0, len, f.r1, x, y);
    if (d2 < best) { best = d2; bx = x; by = y; }
    d2 = closest2d(h, rho, len, f.r1, len, 0, x, y);
    if (d2 < best) { best = d2; bx = x; by = y; }
    value = std::sqrt(best);
    qh = bx;
    qr = by;
  }
  if (q) {
    const Vec3 e = rho > 1e-300 ? Vec3(radial / rho) : anyPerpendicular(f.a);
    *q = f.c0 + qh * f.a + qr * e;
  }
  return value;
}

Vec3 frustumSupport(const Frustum& f, const Vec3& w) {
  const Vec3 ww = w - w.dot(f.a) * f.a;
  const double n = ww.norm();
  const Vec3 e = n > 1e-300 ? Vec3(ww / n) : Vec3::Zero();
  const Vec3 p0 = f.c0 + f.r0 * e;
  const Vec3 p1 = f.c0 + f.len * f.a + f.r1 * e;
  return w.dot(p0) >= w.dot(p1) ? p0 : p1;
}

TriangleSdf triangleSdf(const Frustum& f, const Vec3& v0, const Vec3& v1, const Vec3& v2, double cutoff,
                        bool boolOnly) {
  TriangleSdf out;
  const Vec3 tri[3] = {v0, v1, v2};
  const Vec3 cr = (v1 - v0).cross(v2 - v0);
  const double crn = cr.norm();
  const Vec3 normal = crn > 0 ? Vec3(cr / crn) : Vec3::Zero();
  const double k = f.len > 0 ? (f.r1 - f.r0) / f.len : 0.0;
  const double sk = std::sqrt(1.0 + k * k);

  // Intersection: some point of the triangle inside the frustum.
  Vec3 witness;
  const double g0 = minConeG(ConeRegion{f.c0, f.a, 0.0, f.len, f.r0, k}, tri, normal, witness);
  if (g0 < 0) {
    if (boolOnly) {
      out.value = g0 / sk; // -(radial margin): not the depth, a negative marker
      out.pointOnTri = witness;
      frustumSdf(f, witness, &out.pointOnTool);
      return out;
    }
    // Depth = the largest t for which the triangle meets the frustum shrunk by t: the root of
    // m(t) = minConeG of the frustum shrunk by t (it meets when m <= 0). Shrinking by t raises
    // g by t sk at every point and only narrows the slab, so m rises with slope >= sk: from a
    // point with m > 0 the root lies at or above t - m / sk, from one with m <= 0 at or below
    // it. Steps to those bounds (or the secant between the bracket's ends, when further) find
    // the root in two evaluations when the deepest point is away from the caps (m's slope is sk
    // there) where bisection took ~45; a step that does not halve the bracket is followed by a
    // bisection.
    const double ub = std::min({-g0 / sk, 0.5 * f.len, std::max(f.r0, f.r1)});
    if (-ub >= cutoff) {
      out.value = -ub; // cannot beat the cutoff
      return out;
    }
    auto shrunk = [&](double t, Vec3& w) {
      const ConeRegion c{f.c0, f.a, t, f.len - t, f.r0 - t * sk, k};
      return minConeG(c, tri, normal, w);
    };
    const double tol = 1e-13 * (1.0 + ub);
    double lo = 0, mLo = g0, hi = ub;
    Vec3 wLo = witness, w;
    double mHi = shrunk(ub, w);
    if (mHi <= 0) {
      lo = ub;
      wLo = w;
    } else {
      bool bisect = false;
      for (int it = 0; it < 120; ++it) {
        const double upper = std::min(hi, lo - mLo / sk);
        const double width = upper - lo;
        if (!(width > tol)) break;
        double t = 0.5 * (lo + upper);
        if (!bisect && std::isfinite(mHi)) {
          t = std::max(hi - mHi / sk, lo + (hi - lo) * (-mLo / (mHi - mLo)));
          t = std::min(t, upper);
          if (!(t > lo && t < hi)) t = 0.5 * (lo + upper);
        }
        const double m = shrunk(t, w);
        if (m <= 0) {
          lo = t;
          mLo = m;
          wLo = w;
        } else {
          hi = t;
          mHi = m;
        }
        bisect = !(std::min(hi, lo - mLo / sk) - lo <= 0.5 * width);
      }
    }
    out.value = -lo;
    out.pointOnTri = wLo;
    frustumSdf(f, wLo, &out.pointOnTool);
    return out;
  }
  if (boolOnly) {
    out.value = std::max(g0 / sk, 0.0); // a lower bound; enough for yes/no
    return out;
  }

  // Separated: vertices/edges by 1-D convex minimisation, the face interior by the support point.
  double best = kInf;
  for (int i = 0; i < 3; ++i) {
    Vec3 pe, pt;
    const double d = edgeDistance(f, tri[i], tri[(i + 1) % 3] - tri[i], pe, pt);
    if (d < best) { best = d; out.pointOnTri = pe; out.pointOnTool = pt; }
  }
  if (crn > 0) {
    for (int sgn = -1; sgn <= 1; sgn += 2) {
      const Vec3 q = frustumSupport(f, double(sgn) * normal);
      const double side = normal.dot(q - v0);
      if (sgn < 0 ? side <= 0 : side >= 0) continue; // frustum not wholly on one side
      const double dist = std::abs(side);
      if (dist >= best) continue;
      const Vec3 x = q - side * normal;
      const double s0 = (v1 - v0).cross(x - v0).dot(normal);
      const double s1 = (v2 - v1).cross(x - v1).dot(normal);
      const double s2 = (v0 - v2).cross(x - v2).dot(normal);
      if (s0 >= 0 && s1 >= 0 && s2 >= 0) {
        best = dist;
        out.pointOnTri = x;
        out.pointOnTool = q;
      }
    }
  }
  out.value = best;
  return out;
}

} // namespace hc::geom
