#include "model/collision/dexel_volume.h"
#include "model/core/error.h"
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <type_traits>
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

namespace hc {

namespace {

// ==================================================================== line intervals
// A line p(t) = o + t e (e unit). Intervals are closed; empty when lo > hi.
struct Iv {
  double lo = kInf, hi = -kInf;
  bool empty() const { return !(lo <= hi); }
};
Iv meet(const Iv& a, const Iv& b) { return {std::max(a.lo, b.lo), std::min(a.hi, b.hi)}; }
Iv hull(const Iv& a, const Iv& b) {
  if (a.empty()) return b;
  if (b.empty()) return a;
  return {std::min(a.lo, b.lo), std::max(a.hi, b.hi)};
}
constexpr Iv kAll{-kInf, kInf};

// t with base-relative height (p - base).a in [s0, s1].
Iv lineSlab(const Vec3& o, const Vec3& e, const Vec3& base, const Vec3& a, double s0, double s1) {
  const double q0 = (o - base).dot(a), qe = e.dot(a);
  if (std::abs(qe) < 1e-15) return (q0 >= s0 && q0 <= s1) ? kAll : Iv{};
  double t0 = (s0 - q0) / qe, t1 = (s1 - q0) / qe;
  if (t0 > t1) std::swap(t0, t1);
  return {t0, t1};
}

// t with (p - base).n <= h.
Iv lineHalfSpace(const Vec3& o, const Vec3& e, const Vec3& base, const Vec3& n, double h) {
  const double q0 = (o - base).dot(n), qe = e.dot(n);
  if (std::abs(qe) < 1e-15) return q0 <= h ? kAll : Iv{};
  const double t = (h - q0) / qe;
  return qe > 0 ? Iv{-kInf, t} : Iv{t, kInf};
}

Iv lineSphere(const Vec3& o, const Vec3& e, const Vec3& c, double r) {
  const Vec3 w = o - c;
  const double b = w.dot(e), disc = b * b - (w.squaredNorm() - r * r);
  if (disc < 0) return {};
  const double s = std::sqrt(disc);
  return {-b - s, -b + s};
}

// The chord t in slab where A t^2 + 2 B t + C <= 0: a line against a frustum's quadric, in
// whichever frame it was written (invA = 1 / A, given so the hot caller can keep it).
[[gnu::always_inline]] inline Iv quadricChord(const Iv& slab, double A, double invA, double B, double C) {
  if (std::abs(A) < 1e-14) {
    if (std::abs(B) < 1e-14) return C <= 0 ? slab : Iv{};
    const double t = -C / (2 * B);
    return meet(slab, B > 0 ? Iv{-kInf, t} : Iv{t, kInf});
  }
  const double disc = B * B - A * C;
  if (A > 0) {
    if (disc < 0) return {};
    const double s = std::sqrt(disc);
    const double lo = (-B - s) * invA, hi = (-B + s) * invA;
    return {std::max(slab.lo, lo), std::min(slab.hi, hi)};
  }
  // A < 0 (a cone seen along its axis): two half-lines, one on each nappe; the slab keeps the
  // real one (the other nappe lies beyond the apex, outside the slab).
  if (disc < 0) return slab;
  const double s = std::sqrt(disc);
  double t1 = (-B + s) * invA, t2 = (-B - s) * invA;
  if (t1 > t2) std::swap(t1, t2);
  const Iv lo = meet(slab, {-kInf, t1}), hi = meet(slab, {t2, kInf});
  if (lo.empty()) return hi;
  if (hi.empty()) return lo;
  return (lo.hi - lo.lo) >= (hi.hi - hi.lo) ? lo : hi;
}

// Frustum along unit axis a from base (height 0, radius r0) to height len (radius r1).
Iv lineFrustum(const Vec3& o, const Vec3& e, const Vec3& base, const Vec3& a, double len, double r0, double r1) {
  const Iv slab = lineSlab(o, e, base, a, 0, len);
  if (slab.empty()) return {};
  const double k = len > 0 ? (r1 - r0) / len : 0;
  const Vec3 d0 = o - base;
  const double h0 = d0.dot(a), he = e.dot(a);
  const Vec3 w0 = d0 - h0 * a, we = e - he * a;
  const double R0 = r0 + k * h0, Rk = k * he;
  const double A = we.squaredNorm() - Rk * Rk, B = w0.dot(we) - R0 * Rk, C = w0.squaredNorm() - R0 * R0;
  return quadricChord(slab, A, 1.0 / A, B, C);
}

// Capsule around segment [A, B] with radius r.
Iv lineCapsule(const Vec3& o, const Vec3& e, const Vec3& A, const Vec3& B, double r) {
  Iv iv = hull(lineSphere(o, e, A, r), lineSphere(o, e, B, r));
  const Vec3 ab = B - A;
  const double len = ab.norm();
  if (len > 1e-12) iv = hull(iv, lineFrustum(o, e, A, ab / len, len, r, r));
  return iv;
}

// Distance from q to the disc (centre c, unit normal a, radius R).
double discDistance(const Vec3& q, const Vec3& c, const Vec3& a, double R) {
  const Vec3 d = q - c;
  const double h = d.dot(a);
  const double rho = (d - h * a).norm();
  if (rho <= R) return std::abs(h);
  return std::sqrt(h * h + (rho - R) * (rho - R));
}

// The disc grown by a ball of radius rc (the bull-nose corner): the distance to the disc is
// convex along the line, so its sublevel set is found by golden section and bisection.
Iv lineDiscBall(const Vec3& o, const Vec3& e, const Vec3& c, const Vec3& a, double R, double rc) {
  const Iv bound = lineSphere(o, e, c, R + rc);
  if (bound.empty()) return {};
  auto f = [&](double t) { return discDistance(o + t * e, c, a, R) - rc; };
  double lo = bound.lo, hi = bound.hi;
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo), f1 = f(x1), f2 = f(x2);
  const double tol = 1e-9 * std::max(1.0, R + rc);
  while (hi - lo > tol) {
    if (f1 < f2) {
      hi = x2; x2 = x1; f2 = f1; x1 = hi - g * (hi - lo); f1 = f(x1);
    } else {
      lo = x1; x1 = x2; f1 = f2; x2 = lo + g * (hi - lo); f2 = f(x2);
    }
  }
  const double tm = 0.5 * (lo + hi);
  if (f(tm) > 0) return {};
  auto edge = [&](double in, double out) {
    for (int k = 0; k < 60 && std::abs(out - in) > tol; ++k) {
      const double m = 0.5 * (in + out);
      (f(m) <= 0 ? in : out) = m;
    }
    return in;
  };
  return {edge(tm, bound.lo), edge(tm, bound.hi)};
}

// ==================================================================== tool pieces
// A convex piece of the tool at a posture, with its bounding capsule [A, B] + R.
struct Piece {
  enum Kind : uint8_t { Frustum, SphereSlab, DiscBallSlab } kind = Frustum;
  Vec3 base = Vec3::Zero(), a = Vec3::UnitZ();
  double len = 0, r0 = 0, r1 = 0; // frustum; SphereSlab: sphere centre base radius r0
  Vec3 slabBase = Vec3::Zero();   // SphereSlab / DiscBallSlab: kept where 0 <= (p - slabBase).a <= slabLen
  double slabLen = 0;
  Vec3 capA = Vec3::Zero(), capB = Vec3::Zero();
  double capR = 0;
  Box3 box;
};

Iv pieceInterval(const Piece& p, const Vec3& o, const Vec3& e) {
  switch (p.kind) {
  case Piece::Frustum: return lineFrustum(o, e, p.base, p.a, p.len, p.r0, p.r1);
  case Piece::SphereSlab: {
    const Iv s = lineSphere(o, e, p.base, p.r0);
    if (s.empty()) return s;
    return meet(s, lineSlab(o, e, p.slabBase, p.a, 0, p.slabLen));
  }
  case Piece::DiscBallSlab: {
    const Iv sl = lineSlab(o, e, p.slabBase, p.a, 0, p.slabLen);
    if (sl.empty()) return sl;
    const Iv s = lineDiscBall(o, e, p.base, p.a, p.r0, p.r1);
    return meet(s, sl);
  }
  }
  return {};
}

Box3 capsuleBox(const Vec3& A, const Vec3& B, double r) {
  Box3 b;
  b.extend(A.cwiseMin(B) - Vec3::Constant(r));
  b.extend(A.cwiseMax(B) + Vec3::Constant(r));
  return b;
}

// Exact box of a disc (centre c, unit normal a, radius r).
void extendDisc(Box3& b, const Vec3& c, const Vec3& a, double r) {
  const Vec3 ext(r * std::sqrt(std::max(0.0, 1 - a.x() * a.x())), r * std::sqrt(std::max(0.0, 1 - a.y() * a.y())),
                 r * std::sqrt(std::max(0.0, 1 - a.z() * a.z())));
  b.extend(c - ext);
  b.extend(c + ext);
}

Piece frustumPiece(const Vec3& base, const Vec3& a, double len, double r0, double r1) {
  Piece p;
  p.kind = Piece::Frustum;
  p.base = base; p.a = a; p.len = len; p.r0 = r0; p.r1 = r1;
  p.capA = base; p.capB = base + len * a; p.capR = std::max(r0, r1);
  extendDisc(p.box, base, a, r0);
  extendDisc(p.box, base + len * a, a, r1);
  return p;
}

// The cutting portion at a posture as up to 2 convex pieces (their union is convex).
int cutterPieces(const Tool& tool, const Vec3& tip, const Vec3& a, Piece* out) {
  const double r = tool.radius(), L = tool.fluteLength;
  int n = 0;
  switch (tool.kind) {
  case CutterKind::Flat:
    out[n++] = frustumPiece(tip, a, L, r, r);
    break;
  case CutterKind::Ball:
  case CutterKind::Taper: {
    Piece s;
    s.kind = Piece::SphereSlab;
    s.base = tip + r * a; s.a = a; s.r0 = r;
    s.slabBase = tip; s.slabLen = L;
    s.capA = s.capB = s.base; s.capR = r;
    s.box = capsuleBox(s.base, s.base, r);
    out[n++] = s;
    if (tool.kind == CutterKind::Ball) {
      if (L > r) out[n++] = frustumPiece(tip + r * a, a, L - r, r, r);
    } else {
      const double st = r * (1 - std::sin(deg2rad(tool.taperAngleDeg)));
      if (L > st) out[n++] = frustumPiece(tip + st * a, a, L - st, tool.cutterRadiusAt(st), tool.cutterRadiusAt(L));
    }
    break;
  }
  case CutterKind::Bull: {
    const double rc = tool.cornerRadius;
    Piece s;
    s.kind = Piece::DiscBallSlab;
    s.base = tip + rc * a; s.a = a; s.r0 = r - rc; s.r1 = rc;
    s.slabBase = tip; s.slabLen = L;
    s.capA = s.capB = s.base; s.capR = r;
    s.box = capsuleBox(s.base, s.base, r);
    out[n++] = s;
    if (L > rc) out[n++] = frustumPiece(tip + rc * a, a, L - rc, r, r);
    break;
  }
  }
  return n;
}

// ==================================================================== exact rasterisation
// Coordinates in the ray plane are integers in units of h / 2^20 from the family origin, so a
// ray centre (i + 0.5) h is the exact integer (2i + 1) 2^19 and edge functions are exact.
using I64 = long long;
using I128 = __int128;
constexpr double kSub = double(1 << 20);

struct QPoint {
  I64 u, v;
};

// Sign of the edge function of edge (A, B) at the ray point p perturbed to (u + e, v + e^2),
// evaluated in the canonical order of its ends so that (A, B) and (B, A) give opposite signs.
int edgeSign(const QPoint& A, const QPoint& B, const QPoint& p) {
  const bool swapEnds = (B.u < A.u) || (B.u == A.u && B.v < A.v);
  const QPoint& a = swapEnds ? B : A;
  const QPoint& b = swapEnds ? A : B;
  const I128 e = I128(b.u - a.u) * I128(p.v - a.v) - I128(b.v - a.v) * I128(p.u - a.u);
  int s;
  if (e > 0) s = 1;
  else if (e < 0) s = -1;
  else if (b.v != a.v) s = b.v > a.v ? -1 : 1; // d e / d u = -(b.v - a.v)
  else s = 1;                                  // b.u > a.u: d e / d v = b.u - a.u > 0
  return swapEnds ? -s : s;
}

} // namespace

// ==================================================================== DexelVolume

PortionCentres portionCentres(const Tool& tool, const Vec3& ref, const Vec3& axis) {
  const Vec3 a = axis.normalized();
  const Vec3 tip = ref - tool.referenceHeight() * a;
  PortionCentres c;
  c.cutter = tip + 0.5 * tool.fluteLength * a;
  c.holder = tip + 0.5 * (tool.fluteLength + tool.totalLength()) * a;
  return c;
}

void DexelVolume::initFamilies(const Box3& area, const DexelVolumeOptions& options) {
  const double h = options.spacing;
  if (!(h > 0) || !std::isfinite(h)) throw InputError("dexel volume", "the spacing must be a positive number");
  if (area.empty() || !area.min.allFinite() || !area.max.allFinite())
    throw InputError("dexel volume", "the area must be a non-empty finite box");
  m_h = h;
  int n[3];
  for (int k = 0; k < 3; ++k) {
    const double cells = std::ceil((area.max[k] - area.min[k]) / h - 1e-9);
    if (cells > 1e6) throw InputError("dexel volume", "more than a million rays along one axis: choose a larger spacing");
    n[k] = std::max(1, int(cells));
  }
  m_area.min = area.min;
  m_area.max = area.min + h * Vec3(n[0], n[1], n[2]);
  double rays = 0;
  for (int d = 0; d < 3; ++d)
    if (d == 2 || options.triDexel) rays += double(n[(d + 1) % 3]) * double(n[(d + 2) % 3]);
  if (rays > 4e8) throw InputError("dexel volume", "more than 400 million rays: choose a larger spacing");
  for (int d = 0; d < 3; ++d) {
    Family& f = m_fam[d];
    f = Family{};
    if (d != 2 && !options.triDexel) continue;
    const int ku = (d + 1) % 3, kv = (d + 2) % 3;
    f.nu = n[ku];
    f.nv = n[kv];
    f.u0 = m_area.min[ku];
    f.v0 = m_area.min[kv];
    f.rays.assign(size_t(f.nu) * size_t(f.nv), Ray{});
    f.tilesU = (f.nu + kTile - 1) / kTile;
    f.tilesV = (f.nv + kTile - 1) / kTile;
    f.tiles.assign(size_t(f.tilesU) * size_t(f.tilesV), DexelSegment{float(kInf), float(-kInf)});
  }
}

DexelVolume::DexelVolume(const Box3& area, const DexelVolumeOptions& options) { initFamilies(area, options); }

DexelVolume DexelVolume::box(const Box3& b, const DexelVolumeOptions& options) {
  DexelVolume v(b, options);
  for (int d = 0; d < 3; ++d) {
    Family& f = v.m_fam[d];
    if (f.nu == 0) continue;
    // Rays whose centre lies in the box's cross-section (the area may be a little larger).
    f.pool.clear();
    for (int j = 0; j < f.nv; ++j)
      for (int i = 0; i < f.nu; ++i) {
        const Vec3 p = v.rayPoint(d, i, j, 0);
        const int ku = (d + 1) % 3, kv = (d + 2) % 3;
        Ray& r = f.rays[size_t(j) * size_t(f.nu) + size_t(i)];
        r.first = uint32_t(f.pool.size());
        if (p[ku] < b.min[ku] || p[ku] > b.max[ku] || p[kv] < b.min[kv] || p[kv] > b.max[kv]) continue;
        f.pool.push_back(DexelSegment{float(b.min[d]), float(b.max[d])});
        r.count = r.cap = 1;
      }
    v.refreshTiles(d);
  }
  return v;
}

DexelVolume DexelVolume::fromMesh(const TriMesh& mesh, const DexelVolumeOptions& options, const std::string& source,
                                  const Box3& areaIn) {
  if (mesh.empty()) throw InputError(source, "the mesh has no triangles (a dexel volume needs a closed mesh)");
  for (const Tri& t : mesh.triangles)
    for (uint32_t c : t)
      if (c >= mesh.vertices.size()) throw InputError(source, "a triangle refers to a vertex that does not exist");
  for (const Vec3& p : mesh.vertices)
    if (!p.allFinite()) throw InputError(source, "a vertex has a non-finite coordinate");
  Box3 area = areaIn;
  if (area.empty()) {
    area = boundingBox(mesh);
    area.min -= Vec3::Constant(options.spacing);
    area.max += Vec3::Constant(options.spacing);
  }
  DexelVolume vol;
  try {
    vol.initFamilies(area, options);
  } catch (const InputError& e) {
    throw InputError(source, e.problem());
  }
  const double h = vol.m_h;
  std::vector<uint32_t> counts;
  std::vector<float> hits;
  std::vector<QPoint> q(mesh.vertices.size());
  for (int d = 0; d < 3; ++d) {
    Family& f = vol.m_fam[d];
    if (f.nu == 0) continue;
    const int ku = (d + 1) % 3, kv = (d + 2) % 3;
    const double unit = h / kSub;
    for (size_t k = 0; k < mesh.vertices.size(); ++k)
      q[k] = QPoint{I64(std::llround((mesh.vertices[k][ku] - f.u0) / unit)),
                    I64(std::llround((mesh.vertices[k][kv] - f.v0) / unit))};
    const I64 half = I64(1) << 19, step = I64(1) << 20;
    // Rays of the triangle's projection: calls emit(ray index, t) for each hit.
    auto raster = [&](size_t t, auto&& emit) {
      const Tri& tri = mesh.triangles[t];
      const QPoint &A = q[tri[0]], &B = q[tri[1]], &C = q[tri[2]];
      const I128 area2 = I128(B.u - A.u) * I128(C.v - A.v) - I128(B.v - A.v) * I128(C.u - A.u);
      if (area2 == 0) return; // a perturbed ray never meets a triangle seen edge-on
      const int orient = area2 > 0 ? 1 : -1;
      const I64 umin = std::min({A.u, B.u, C.u}), umax = std::max({A.u, B.u, C.u});
      const I64 vmin = std::min({A.v, B.v, C.v}), vmax = std::max({A.v, B.v, C.v});
      // Ray i has centre (2i+1) half; the perturbation moves it up, so include a centre equal
      // to the max (the edge test decides).
      auto firstRay = [&](I64 lo) { return std::max<I64>(0, (lo - half + step - 1) >= 0 ? (lo - half + step - 1) / step : 0); };
      const I64 i0 = firstRay(umin), j0 = firstRay(vmin);
      const I64 i1 = std::min<I64>(f.nu - 1, umax < half ? -1 : (umax - half) / step);
      const I64 j1 = std::min<I64>(f.nv - 1, vmax < half ? -1 : (vmax - half) / step);
      const Vec3 &P0 = mesh.vertices[tri[0]], &P1 = mesh.vertices[tri[1]], &P2 = mesh.vertices[tri[2]];
      for (I64 j = j0; j <= j1; ++j)
        for (I64 i = i0; i <= i1; ++i) {
          const QPoint p{(2 * i + 1) * half, (2 * j + 1) * half};
          if (edgeSign(A, B, p) != orient || edgeSign(B, C, p) != orient || edgeSign(C, A, p) != orient) continue;
          // Barycentric weights from the exact edge functions (in double).
          const double w0 = double(I128(C.u - B.u) * I128(p.v - B.v) - I128(C.v - B.v) * I128(p.u - B.u));
          const double w1 = double(I128(A.u - C.u) * I128(p.v - C.v) - I128(A.v - C.v) * I128(p.u - C.u));
          const double w2 = double(I128(B.u - A.u) * I128(p.v - A.v) - I128(B.v - A.v) * I128(p.u - A.u));
          const double s = w0 + w1 + w2;
          const double tt = (w0 * P0[d] + w1 * P1[d] + w2 * P2[d]) / s;
          emit(size_t(j) * size_t(f.nu) + size_t(i), tt);
        }
    };
    counts.assign(f.rays.size() + 1, 0);
    for (size_t t = 0; t < mesh.triangles.size(); ++t) raster(t, [&](size_t r, double) { ++counts[r + 1]; });
    for (size_t r = 0; r < f.rays.size(); ++r) counts[r + 1] += counts[r];
    hits.resize(counts.back());
    {
      std::vector<uint32_t> fill(counts.begin(), counts.end() - 1);
      for (size_t t = 0; t < mesh.triangles.size(); ++t)
        raster(t, [&](size_t r, double tt) { hits[fill[r]++] = float(tt); });
    }
    size_t oddRays = 0;
    f.pool.clear();
    f.pool.reserve(hits.size() / 2);
    for (size_t r = 0; r < f.rays.size(); ++r) {
      float* b = hits.data() + counts[r];
      float* e = hits.data() + counts[r + 1];
      const size_t n = size_t(e - b);
      f.rays[r].first = uint32_t(f.pool.size());
      if (n == 0) continue;
      if (n % 2) {
        ++oddRays;
        continue;
      }
      std::sort(b, e);
      size_t added = 0;
      for (size_t k = 0; k + 1 < n; k += 2) {
        if (!(b[k + 1] > b[k])) continue;
        if (added > 0 && f.pool.back().t1 >= b[k]) {
          f.pool.back().t1 = std::max(f.pool.back().t1, b[k + 1]);
        } else {
          f.pool.push_back({b[k], b[k + 1]});
          ++added;
        }
      }
      if (added > 0xFFFF) throw InputError(source, "a ray crosses more than 65535 material segments");
      f.rays[r].count = f.rays[r].cap = uint16_t(added);
    }
    if (oddRays > 0)
      throw InputError(source, "the mesh is not closed: " + std::to_string(oddRays) + " of the " +
                                   "xyz"[d] + " rays cross its surface an odd number of times");
    if (f.pool.size() > 0xFFFFFFF0u) throw InputError(source, "too many dexel segments: choose a larger spacing");
    vol.refreshTiles(d);
  }
  return vol;
}

void DexelVolume::refreshTiles(int d) {
  Family& f = m_fam[d];
  for (auto& t : f.tiles) t = DexelSegment{float(kInf), float(-kInf)};
  for (int j = 0; j < f.nv; ++j)
    for (int i = 0; i < f.nu; ++i) {
      const Ray& r = f.rays[size_t(j) * size_t(f.nu) + size_t(i)];
      if (r.count == 0) continue;
      DexelSegment& t = f.tiles[size_t(j / kTile) * size_t(f.tilesU) + size_t(i / kTile)];
      t.t0 = std::min(t.t0, f.pool[r.first].t0);
      t.t1 = std::max(t.t1, f.pool[r.first + r.count - 1].t1);
    }
}

const DexelSegment* DexelVolume::segments(int d, int i, int j, size_t& count) const {
  count = 0;
  if (d < 0 || d > 2) return nullptr;
  const Family& f = m_fam[d];
  if (i < 0 || j < 0 || i >= f.nu || j >= f.nv) {
    count = 0;
    return nullptr;
  }
  const Ray& r = f.rays[size_t(j) * size_t(f.nu) + size_t(i)];
  count = r.count;
  return f.pool.data() + r.first;
}

Vec3 DexelVolume::rayPoint(int d, int i, int j, double t) const {
  const Family& f = m_fam[d];
  Vec3 p;
  p[d] = t;
  p[(d + 1) % 3] = f.u0 + (i + 0.5) * m_h;
  p[(d + 2) % 3] = f.v0 + (j + 0.5) * m_h;
  return p;
}

double DexelVolume::volume(int d) const {
  if (d < 0 || d > 2) return 0;
  const Family& f = m_fam[d];
  double len = 0;
  for (const Ray& r : f.rays)
    for (uint32_t k = 0; k < r.count; ++k) len += double(f.pool[r.first + k].t1) - double(f.pool[r.first + k].t0);
  return len * m_h * m_h;
}

int DexelVolume::familyCount() const {
  int n = 0;
  for (const Family& f : m_fam) n += f.nu > 0;
  return n;
}

double DexelVolume::volume() const {
  double v = 0;
  for (int d = 0; d < 3; ++d)
    if (m_fam[d].nu > 0) v += volume(d);
  const int n = familyCount();
  return n ? v / n : 0.0;
}

size_t DexelVolume::segmentCount() const {
  size_t n = 0;
  for (const Family& f : m_fam)
    for (const Ray& r : f.rays) n += r.count;
  return n;
}

size_t DexelVolume::rayCount() const {
  size_t n = 0;
  for (const Family& f : m_fam) n += f.rays.size();
  return n;
}

size_t DexelVolume::memoryBytes() const {
  size_t n = sizeof(*this);
  for (const Family& f : m_fam)
    n += f.rays.capacity() * sizeof(Ray) + f.pool.capacity() * sizeof(DexelSegment) +
         f.tiles.capacity() * sizeof(DexelSegment);
  return n;
}

// ==================================================================== traversal
// Visits the rays of family d with material whose (u, v) lies in the box's projection. Per tile,
// tileFn(uvBox, t0, t1) (the tile's ray centres and material range along d) returns a mask of
// the shape's pieces that may meet it (0: skip the tile); rayFn(i, j, ray, mask) gets the rest.
template <class TileFn, class RayFn>
void DexelVolume::forRaysIn(int d, const Box3& box, TileFn&& tileFn, RayFn&& rayFn, int stride) const {
  const Family& f = m_fam[d];
  if (f.nu == 0 || box.empty()) return;
  const int ku = (d + 1) % 3, kv = (d + 2) % 3;
  const int i0 = std::max(0, int(std::ceil((box.min[ku] - f.u0) / m_h - 0.5)));
  const int i1 = std::min(f.nu - 1, int(std::floor((box.max[ku] - f.u0) / m_h - 0.5)));
  const int j0 = std::max(0, int(std::ceil((box.min[kv] - f.v0) / m_h - 0.5)));
  const int j1 = std::min(f.nv - 1, int(std::floor((box.max[kv] - f.v0) / m_h - 0.5)));
  if (i0 > i1 || j0 > j1) return;
  for (int tj = j0 / kTile; tj <= j1 / kTile; ++tj)
    for (int ti = i0 / kTile; ti <= i1 / kTile; ++ti) {
      const DexelSegment& tile = f.tiles[size_t(tj) * size_t(f.tilesU) + size_t(ti)];
      if (!(tile.t1 >= tile.t0)) continue;
      const int ja = std::max(j0, tj * kTile), jb = std::min(j1, tj * kTile + kTile - 1);
      const int ia = std::max(i0, ti * kTile), ib = std::min(i1, ti * kTile + kTile - 1);
      const double uLo = f.u0 + (ia + 0.5) * m_h, uHi = f.u0 + (ib + 0.5) * m_h;
      const double vLo = f.v0 + (ja + 0.5) * m_h, vHi = f.v0 + (jb + 0.5) * m_h;
      const uint32_t mask = tileFn(uLo, uHi, vLo, vHi, double(tile.t0), double(tile.t1));
      if (!mask) continue;
      const int js = (ja + stride - 1) / stride * stride, is = (ia + stride - 1) / stride * stride;
      for (int j = js; j <= jb; j += stride)
        for (int i = is; i <= ib; i += stride) {
          const Ray& r = f.rays[size_t(j) * size_t(f.nu) + size_t(i)];
          if (r.count == 0) continue;
          rayFn(i, j, r, mask);
        }
    }
}

// ==================================================================== interference
namespace {

// Body chords closer than this along a ray are merged into one element [mm].
constexpr double kMergeGap = 1e-9;

// Calls f(portion, l, h) for the parts of the material segment [s0, s1] inside a ray's body
// element [bLo, bHi] (portion 0, when body) and cutter chord [cLo, cHi] (portion 1, when cut),
// where they are not empty: body first, as every path lists them.
template <class F>
[[gnu::always_inline]] inline void segmentOverlaps(double s0, double s1, bool body, double bLo, double bHi, bool cut,
                                                   double cLo, double cHi, F&& f) {
  if (body) {
    const double l = std::max(s0, bLo), h = std::min(s1, bHi);
    if (h > l) f(0, l, h);
  }
  if (cut) {
    const double l = std::max(s0, cLo), h = std::min(s1, cHi);
    if (h > l) f(1, l, h);
  }
}

// A tool piece as the rays of one family see it: its base and axis in the family frame (u, v
// across the rays, t along them; a ray is the line (u, v, t) with t free), for chords in
// closed form, and the shadow of its bounding capsule on the ray plane for the row ranges.
struct RayPiece {
  const Piece* piece = nullptr;
  uint8_t kind = Piece::Frustum;
  double bu = 0, bv = 0, bd = 0; // frustum base / sphere centre / disc centre
  double su = 0, sv = 0, sd = 0; // slab base (slab pieces)
  double au = 0, av = 0, ad = 0; // axis
  double len = 0, r0 = 0, k = 0; // frustum: radius r0 + k h at height h in [0, len]; sphere: r0
  double A = 0, invA = 0, Rk = 0; // frustum: the chord quadratic's t^2 coefficient, 1 / A, k * ad
  double invAd = 0;              // 1 / ad (0 when the rays run across the axis)
  double slabLen = 0;
  double pu0 = 0, pv0 = 0, pu1 = 0, pv1 = 0, capR = 0; // bounding capsule's shadow
  double boxU0 = 0, boxU1 = 0, boxV0 = 0, boxV1 = 0, boxD0 = 0, boxD1 = 0;
};

RayPiece rayPiece(const Piece& p, int d) {
  const int ku = (d + 1) % 3, kv = (d + 2) % 3;
  RayPiece r;
  r.piece = &p;
  r.kind = p.kind;
  r.bu = p.base[ku]; r.bv = p.base[kv]; r.bd = p.base[d];
  r.su = p.slabBase[ku]; r.sv = p.slabBase[kv]; r.sd = p.slabBase[d];
  r.au = p.a[ku]; r.av = p.a[kv]; r.ad = p.a[d];
  r.invAd = std::abs(r.ad) < 1e-15 ? 0.0 : 1.0 / r.ad;
  r.len = p.len;
  r.r0 = p.r0;
  r.k = p.len > 0 ? (p.r1 - p.r0) / p.len : 0;
  r.Rk = r.k * r.ad;
  r.A = (1 - r.ad * r.ad) - r.Rk * r.Rk;
  r.invA = std::abs(r.A) < 1e-14 ? 0.0 : 1.0 / r.A;
  r.slabLen = p.slabLen;
  r.pu0 = p.capA[ku]; r.pv0 = p.capA[kv]; r.pu1 = p.capB[ku]; r.pv1 = p.capB[kv]; r.capR = p.capR;
  r.boxU0 = p.box.min[ku]; r.boxU1 = p.box.max[ku];
  r.boxV0 = p.box.min[kv]; r.boxV1 = p.box.max[kv];
  r.boxD0 = p.box.min[d]; r.boxD1 = p.box.max[d];
  return r;
}

// t with height h0 + t ad in [0, len] (h0 the height at t = 0).
inline Iv raySlab(double h0, double invAd, double len) {
  if (invAd == 0) return (h0 >= 0 && h0 <= len) ? kAll : Iv{};
  const double t0 = -h0 * invAd, t1 = (len - h0) * invAd;
  return {std::min(t0, t1), std::max(t0, t1)};
}

// The chord of ray (u, v) with a frustum piece: lineFrustum in the family frame.
[[gnu::always_inline]] inline Iv rayFrustum(const RayPiece& p, double u, double v) {
  const double du = u - p.bu, dv = v - p.bv, dd = -p.bd;
  const double h0 = du * p.au + dv * p.av + dd * p.ad;
  const Iv slab = raySlab(h0, p.invAd, p.len);
  if (slab.empty()) return slab;
  const double R0 = p.r0 + p.k * h0;
  const double A = p.A, B = (dd - p.ad * h0) - R0 * p.Rk;
  const double C = (du * du + dv * dv + dd * dd - h0 * h0) - R0 * R0;
  return quadricChord(slab, A, p.invA, B, C);
}

// The chord of ray (u, v) with any piece (o: the ray's point at t = 0, for the general pieces).
// The point (u, v, t) of family d's frame in the workpiece frame.
inline Vec3 familyPoint(int d, double u, double v, double t) {
  switch (d) {
  case 0: return Vec3(t, u, v);
  case 1: return Vec3(v, t, u);
  default: return Vec3(u, v, t);
  }
}

[[gnu::always_inline]] inline Iv rayPieceInterval(const RayPiece& p, double u, double v, int d) {
  switch (p.kind) {
  case Piece::Frustum: return rayFrustum(p, u, v);
  case Piece::SphereSlab: {
    const double du = u - p.bu, dv = v - p.bv, disc = p.r0 * p.r0 - du * du - dv * dv;
    if (disc < 0) return {};
    const double s = std::sqrt(disc);
    const double h0 = (u - p.su) * p.au + (v - p.sv) * p.av - p.sd * p.ad;
    return meet(Iv{p.bd - s, p.bd + s}, raySlab(h0, p.invAd, p.slabLen));
  }
  default: {
    Vec3 e = Vec3::Zero();
    e[d] = 1;
    return pieceInterval(*p.piece, familyPoint(d, u, v, 0), e);
  }
  }
}

// ==================================================================== row chord kernels
// The chords of one row's rays with one piece, a vector of rays at a time (dexel_chords.inc):
// SSE2 (two lanes, the x86-64 baseline), AVX2 (four) and AVX-512 (eight), each where the CPU
// has it. The scalar kernel is rayPieceInterval ray by ray; the vector kernels cover the
// frustums with A > 0 and the ball, and give the same chords bit for bit (the other pieces stay
// scalar).
#if defined(__x86_64__) && defined(__GNUC__)
#define HC_DEXEL_SIMD 1
namespace chords_sse2 {
using Vd = double __attribute__((vector_size(16)));
constexpr int kLanes = 2;
[[gnu::always_inline]] inline Vd vsqrt(Vd x) { return _mm_sqrt_pd(x); }
template <class M> [[gnu::always_inline]] inline bool vany(M m) { return _mm_movemask_pd(__m128d(m)) != 0; }
#include "model/collision/dexel_chords.inc"
} // namespace chords_sse2
#pragma GCC push_options
#pragma GCC target("avx2")
namespace chords_avx2 {
using Vd = double __attribute__((vector_size(32)));
constexpr int kLanes = 4;
[[gnu::always_inline]] inline Vd vsqrt(Vd x) { return _mm256_sqrt_pd(x); }
template <class M> [[gnu::always_inline]] inline bool vany(M m) { return _mm256_movemask_pd(__m256d(m)) != 0; }
#include "model/collision/dexel_chords.inc"
} // namespace chords_avx2
#pragma GCC pop_options
#pragma GCC push_options
#pragma GCC target("avx512f,avx512dq")
// AVX-512 F brings FMA: keep a * b + c two roundings, as the scalar path has them.
#pragma GCC optimize("fp-contract=off")
// GCC 12's _mm512_sqrt_pd starts from _mm512_undefined_pd, which it then warns about.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
namespace chords_avx512 {
using Vd = double __attribute__((vector_size(64)));
constexpr int kLanes = 8;
[[gnu::always_inline]] inline Vd vsqrt(Vd x) { return _mm512_sqrt_pd(x); }
template <class M> [[gnu::always_inline]] inline bool vany(M m) { return _mm512_movepi64_mask(__m512i(m)) != 0; }
#include "model/collision/dexel_chords.inc"
} // namespace chords_avx512
#pragma GCC diagnostic pop
#pragma GCC pop_options
#else
#define HC_DEXEL_SIMD 0
#endif

// The widest vector of any kernel: the row buffers have this much room past their last ray.
constexpr int kMaxLanes = 8;

DexelKernel bestKernel() {
#if HC_DEXEL_SIMD
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq")) return DexelKernel::Avx512;
  return __builtin_cpu_supports("avx2") ? DexelKernel::Avx2 : DexelKernel::Sse2;
#else
  return DexelKernel::Scalar;
#endif
}

std::atomic<DexelKernel> s_dexelKernel{bestKernel()};

// The chords of piece p with rays i0 + k stride (k < n) of row v into lo[k], hi[k]; empty where
// the ray's material [mlo[k], mhi[k]] misses the piece's extent along the rays.
void rowChords(DexelKernel kernel, const RayPiece& p, int d, double v, double u0, double h, int i0, int stride,
               int n, const double* mlo, const double* mhi, double* lo, double* hi) {
#if HC_DEXEL_SIMD
  const bool frustum = p.kind == Piece::Frustum && !(std::abs(p.A) < 1e-14) && p.A > 0;
  const bool sphere = p.kind == Piece::SphereSlab;
  if (kernel != DexelKernel::Scalar && (frustum || sphere)) {
    if (kernel == DexelKernel::Avx512) {
      if (frustum) chords_avx512::frustumChords(p, v, u0, h, i0, stride, n, mlo, mhi, lo, hi);
      else chords_avx512::sphereChords(p, v, u0, h, i0, stride, n, mlo, mhi, lo, hi);
    } else if (kernel == DexelKernel::Avx2) {
      if (frustum) chords_avx2::frustumChords(p, v, u0, h, i0, stride, n, mlo, mhi, lo, hi);
      else chords_avx2::sphereChords(p, v, u0, h, i0, stride, n, mlo, mhi, lo, hi);
    } else {
      if (frustum) chords_sse2::frustumChords(p, v, u0, h, i0, stride, n, mlo, mhi, lo, hi);
      else chords_sse2::sphereChords(p, v, u0, h, i0, stride, n, mlo, mhi, lo, hi);
    }
    return;
  }
#endif
  for (int k = 0; k < n; ++k) {
    Iv iv;
    if (!(p.boxD1 < mlo[k] || p.boxD0 > mhi[k])) iv = rayPieceInterval(p, u0 + (i0 + k * stride + 0.5) * h, v, d);
    lo[k] = iv.lo;
    hi[k] = iv.hi;
  }
}

// The u range of row v that can meet the piece: the row's section of the shadow of the piece's
// bounding capsule (the projected axis segment grown by its radius), clipped to the piece's box.
// A superset of the rays that meet the piece; the chords decide.
inline bool rowRange(const RayPiece& p, double v, double& lo, double& hi) {
  if (v < p.boxV0 || v > p.boxV1) return false;
  lo = kInf;
  hi = -kInf;
  const double R = p.capR;
  auto disc = [&](double cu, double cv) {
    const double dv = v - cv, w2 = R * R - dv * dv;
    if (w2 < 0) return;
    const double w = std::sqrt(w2);
    lo = std::min(lo, cu - w);
    hi = std::max(hi, cu + w);
  };
  disc(p.pu0, p.pv0);
  disc(p.pu1, p.pv1);
  const double wu = p.pu1 - p.pu0, wv = p.pv1 - p.pv0, L2 = wu * wu + wv * wv;
  if (L2 > 1e-18) {
    // 0 <= (x - P0).w <= L2 and |(x - P0) x w| <= R |w|, both linear in u along the row.
    double a = -kInf, b = kInf;
    auto clip = [&](double alpha, double beta, double l, double h) { // l <= alpha u + beta <= h
      if (alpha == 0) {
        if (beta < l || beta > h) a = kInf, b = -kInf;
        return;
      }
      double x0 = (l - beta) / alpha, x1 = (h - beta) / alpha;
      if (x0 > x1) std::swap(x0, x1);
      a = std::max(a, x0);
      b = std::min(b, x1);
    };
    const double dv = v - p.pv0, Rl = R * std::sqrt(L2);
    clip(wu, dv * wv - p.pu0 * wu, 0, L2);
    clip(wv, -p.pu0 * wv - dv * wu, -Rl, Rl);
    if (a <= b) {
      lo = std::min(lo, a);
      hi = std::max(hi, b);
    }
  }
  const double eps = 1e-9 * (1 + R);
  lo = std::max(lo - eps, p.boxU0);
  hi = std::min(hi + eps, p.boxU1);
  return lo <= hi;
}

// Stores the hits in the caller's buffer. A hit: family d, ray (u, v), the element's centre tc
// and the intersected part's mid point tm along the ray, its length dz. The sinks keep their
// state in plain members (no indexing by portion or family per hit) so that it stays in
// registers across the traversal.
struct HitSink {
  DexelHit* out;
  size_t capacity;
  size_t count = 0;
  bool truncated = false;
  void endFamily(int) {}
  [[gnu::always_inline]] void operator()(int d, double u, double v, double tc, double tm, double dz, bool holder) {
    if (count < capacity) out[count++] = DexelHit{familyPoint(d, u, v, tc), familyPoint(d, u, v, tm), dz, holder, uint8_t(d)};
    else truncated = true;
  }
};

// Accumulates eqs. 9-11's sums per portion, in a form with no cross product per hit: with
// w = dz / |C - mid| and delta = tc - tm (centre = mid + delta e_d),
//   sum f = W C - P,   sum centre x f = P x C + sum_d e_d x (S_d C - R_d),
// where W = sum w, P = sum w mid, S_d = sum delta w and R_d = sum delta w mid over family d.
struct SumSink {
  struct Portion {
    Vec3 C = Vec3::Zero();
    double W = 0, S = 0, depth = 0; // S, R: the current family's
    Vec3 P = Vec3::Zero(), R = Vec3::Zero();
    size_t hits = 0;
    Vec3 moment = Vec3::Zero(); // the families done: sum_d e_d x (S_d C - R_d)
    [[gnu::always_inline]] void add(const Vec3& mid, double delta, double dz) {
      const double n = (C - mid).norm();
      if (!(n > 0)) return;
      const double w = dz / n, dw = delta * w;
      W += w;
      P += w * mid;
      S += dw;
      R += dw * mid;
      depth += dz;
      ++hits;
    }
    void endFamily(int d) {
      moment += Vec3::Unit(d).cross(S * C - R);
      S = 0;
      R = Vec3::Zero();
    }
    Vec3 force() const { return W * C - P; }
    Vec3 totalMoment() const { return P.cross(C) + moment; }
  };
  Portion holder, cutter;
  void endFamily(int d) {
    holder.endFamily(d);
    cutter.endFamily(d);
  }
  [[gnu::always_inline]] void operator()(int d, double u, double v, double tc, double tm, double dz, bool isHolder) {
    const Vec3 mid = familyPoint(d, u, v, tm);
    if (isHolder) holder.add(mid, tc - tm, dz);
    else cutter.add(mid, tc - tm, dz);
  }
};

} // namespace

template <class Sink>
Sink DexelVolume::interferenceImpl(const Tool& tool, const Vec3& ref, const Vec3& axis, int stride, Sink sink,
                                   DexelQueryResult& resOut) const noexcept {
  if (stride < 1) stride = 1;
  const double an = axis.norm();
  if (!ref.allFinite() || !axis.allFinite() || !(an > 0)) return sink;
  DexelQueryResult res = resOut; // accumulated locally, stored at the end
  const Vec3 a = axis / an;
  const Vec3 tip = ref - tool.referenceHeight() * a;
  BodySegment segs[kMaxBodySegments];
  const int ns = tool.bodySegmentsInto(segs);
  // Pieces 0..ns-1: body (stacked along the axis); ns..np-1: the cutter (a convex union).
  constexpr int kMaxPieces = kMaxBodySegments + 2;
  Piece pieces[kMaxPieces];
  for (int k = 0; k < ns; ++k)
    pieces[k] = frustumPiece(tip + segs[k].s0 * a, a, segs[k].s1 - segs[k].s0, segs[k].r0, segs[k].r1);
  const int nc = cutterPieces(tool, tip, a, pieces + ns);
  const int np = ns + nc;
  RayPiece rp[kMaxPieces];
  int lo[kMaxPieces], hi[kMaxPieces], act[kMaxPieces];
  Iv ivs[kMaxBodySegments];
  // One chunk of a row: its candidate rays, their material's extent along the rays (+inf, -inf
  // for the others), and each active piece's chords (room for a vector past the last ray).
  constexpr int kChunk = 128;
  struct Candidate {
    const DexelSegment* sg;
    uint32_t count;
    int k; // ray c0 + k stride of the chunk
  };
  Candidate cand[kChunk];
  double kMlo[kChunk + kMaxLanes], kMhi[kChunk + kMaxLanes];
  // Per ray of the chunk: 0 one segment, 2 several (the vector path), 1 the scalar way (two body
  // elements).
  double kCplx[kChunk + kMaxLanes];
  // Per ray of the span kFirst..kLast: its body element and cutter chord (the vector path).
  double rbL[kChunk + kMaxLanes], rbH[kChunk + kMaxLanes], rcL[kChunk + kMaxLanes], rcH[kChunk + kMaxLanes];
  // The hits of the chunk's rays of several segments per portion, for the vector sums
  // (SumSink), and the candidates that go the scalar way.
  constexpr int kMaxEntries = 2 * kChunk;
  struct HitList {
    double u[kMaxEntries + kMaxLanes], tm[kMaxEntries + kMaxLanes], dz[kMaxEntries + kMaxLanes],
        delta[kMaxEntries + kMaxLanes];
  };
  HitList hitList[2];
  int xray[kChunk];
  double chLo[kMaxPieces][kChunk + kMaxLanes], chHi[kMaxPieces][kChunk + kMaxLanes];
  const DexelKernel kernel = s_dexelKernel.load(std::memory_order_relaxed);
  for (int d = 0; d < 3; ++d) {
    const Family& f = m_fam[d];
    if (f.nu == 0) continue;
    // Read once: the stores to the chunk's buffers would otherwise make the compiler reload them.
    const DexelSegment* const pool = f.pool.data();
    const double u0 = f.u0, sp = m_h;
    double vMin = kInf, vMax = -kInf;
    for (int k = 0; k < np; ++k) {
      rp[k] = rayPiece(pieces[k], d);
      vMin = std::min(vMin, rp[k].boxV0);
      vMax = std::max(vMax, rp[k].boxV1);
    }
    int j0 = std::max(0, int(std::ceil((vMin - f.v0) / m_h - 0.5)));
    const int j1 = std::min(f.nv - 1, int(std::floor((vMax - f.v0) / m_h - 0.5)));
    j0 = (j0 + stride - 1) / stride * stride;
    for (int j = j0; j <= j1; j += stride) {
      const double v = f.v0 + (j + 0.5) * m_h;
      int nBody = 0, nAct = 0; // act[0..nBody): body pieces of this row, act[nBody..nAct): cutter pieces
      int ia = f.nu, ib = -1;
      double dLo = kInf, dHi = -kInf;
      const DexelSegment* tileRow = f.tiles.data() + size_t(j / kTile) * size_t(f.tilesU);
      for (int k = 0; k < np; ++k) {
        double ulo, uhi;
        if (!rowRange(rp[k], v, ulo, uhi)) continue;
        int i0 = std::max(0, int(std::ceil((ulo - f.u0) / m_h - 0.5)));
        const int i1 = std::min(f.nu - 1, int(std::floor((uhi - f.u0) / m_h - 0.5)));
        i0 = (i0 + stride - 1) / stride * stride;
        if (i0 > i1) continue;
        // Keep the piece only where some tile of its range has material along its extent.
        bool near = false;
        for (int t = i0 / kTile; t <= i1 / kTile && !near; ++t)
          near = double(tileRow[t].t1) >= rp[k].boxD0 && double(tileRow[t].t0) <= rp[k].boxD1;
        if (!near) continue;
        act[nAct] = k;
        lo[nAct] = i0;
        hi[nAct] = i1;
        ++nAct;
        nBody += k < ns;
        ia = std::min(ia, i0);
        ib = std::max(ib, i1);
        dLo = std::min(dLo, rp[k].boxD0);
        dHi = std::max(dHi, rp[k].boxD1);
      }
      if (nAct == 0) continue;
      const Ray* rowRays = f.rays.data() + size_t(j) * size_t(f.nu);
      // The row in chunks of up to kChunk rays: first the rays with material near the tool
      // (candidates), then each piece's chords over the span of candidates in its range
      // (rowChords, a vector of rays at a time; empty where the piece is out of range or away
      // from the ray's material), then the merge with the material segments ray by ray.
      for (int c0 = ia; c0 <= ib; c0 += kChunk * stride) {
        const int n = std::min(kChunk, (ib - c0) / stride + 1);
        int nr = 0;
        // Every ray of the chunk gets its material's extent (+inf, -inf where it is no
        // candidate), and the vectors past n read no-candidates too.
        for (int k = n; k < n + kMaxLanes; ++k) kMlo[k] = kInf, kMhi[k] = -kInf, kCplx[k] = 0;
        for (int k = 0; k < n;) {
          const int i = c0 + k * stride;
          // The chunk's rays in this tile: up to the first multiple of stride in the next one.
          // (No division at stride 1, the full resolution: this runs once per tile.)
          const int tileEnd = (i / kTile + 1) * kTile;
          const int kEnd =
              stride == 1 ? std::min(n, tileEnd - c0) : std::min(n, ((tileEnd + stride - 1) / stride * stride - c0) / stride);
          const DexelSegment& tile = tileRow[i / kTile];
          if (!(double(tile.t1) >= dLo && double(tile.t0) <= dHi)) { // no material near the tool in this tile
            for (; k < kEnd; ++k) kMlo[k] = kInf, kMhi[k] = -kInf, kCplx[k] = 0;
            continue;
          }
          for (; k < kEnd; ++k) {
            const Ray& r = rowRays[c0 + k * stride];
            double mlo = kInf, mhi = -kInf;
            if (r.count > 0) {
              const DexelSegment* sg = pool + r.first;
              const double lo0 = sg[0].t0, hi1 = sg[r.count - 1].t1;
              if (!(hi1 < dLo || lo0 > dHi)) {
                mlo = lo0;
                mhi = hi1;
                cand[nr++] = Candidate{sg, r.count, k};
              }
            }
            kMlo[k] = mlo;
            kMhi[k] = mhi;
            kCplx[k] = r.count > 1 ? 2.0 : 0.0;
          }
        }
        res.raysVisited += size_t(nr);
        if (nr == 0) continue;
        const int kFirst = cand[0].k, kLast = cand[nr - 1].k;
        int nbq = 0, ncq = 0; // the chunk's body pieces bq[0..nbq), cutter pieces cq[0..ncq)
        int bq[kMaxPieces], cq[kMaxPieces];
        for (int q = 0; q < nAct; ++q) {
          // The piece's rays lo[q]..hi[q] (lo[q] a multiple of stride, as c0) as chunk indices.
          const int a = std::max(kFirst, (lo[q] - c0) / stride);
          const int b = hi[q] < c0 ? -1 : std::min(kLast, (hi[q] - c0) / stride);
          if (a > b) continue;
          double* cl = chLo[q];
          double* chh = chHi[q];
          for (int k = kFirst; k < a; ++k) cl[k] = kInf, chh[k] = -kInf;
          rowChords(kernel, rp[act[q]], d, v, u0, sp, c0 + a * stride, stride, b - a + 1, kMlo + a, kMhi + a, cl + a,
                    chh + a);
          for (int k = b + 1; k <= kLast; ++k) cl[k] = kInf, chh[k] = -kInf;
          if (q < nBody) bq[nbq++] = q;
          else cq[ncq++] = q;
        }
        // The merge, with the family a constant so that the sinks' points need no switch. A ray
        // the scalar way: its body chords sorted and merged, then each segment against them.
        auto merge = [&](auto family) __attribute__((always_inline)) {
          constexpr int D = decltype(family)::value;
          auto emit = [&](double u, double s0, double s1, double l, double h, bool holder) __attribute__((always_inline)) {
            const double depth = h - l;
            ++res.found;
            if (holder) {
              res.bodyHit = true;
              res.bodyDepthMax = std::max(res.bodyDepthMax, depth);
            } else {
              res.cutterHit = true;
              res.cutterDepthMax = std::max(res.cutterDepthMax, depth);
            }
            sink(D, u, v, 0.5 * (s0 + s1), 0.5 * (l + h), depth, holder);
          };
          auto scalarRay = [&](const Candidate& cd) __attribute__((always_inline)) {
            const int k = cd.k;
            int ni = 0;
            for (int b = 0; b < nbq; ++b) {
              const Iv iv{chLo[bq[b]][k], chHi[bq[b]][k]};
              if (!(iv.hi > iv.lo)) continue;
              int at = ni++;
              while (at > 0 && ivs[at - 1].lo > iv.lo) {
                ivs[at] = ivs[at - 1];
                --at;
              }
              ivs[at] = iv;
            }
            Iv civ;
            for (int b = 0; b < ncq; ++b) civ = hull(civ, Iv{chLo[cq[b]][k], chHi[cq[b]][k]});
            if (ni == 0 && civ.empty()) return;
            int nm = 0;
            for (int m = 0; m < ni; ++m) {
              // Stacked pieces meet at a shared end plane: chords that touch there to rounding
              // (kMergeGap) are one element.
              if (nm > 0 && ivs[m].lo <= ivs[nm - 1].hi + kMergeGap) ivs[nm - 1].hi = std::max(ivs[nm - 1].hi, ivs[m].hi);
              else ivs[nm++] = ivs[m];
            }
            const double u = u0 + (c0 + k * stride + 0.5) * sp;
            const DexelSegment* sg = cd.sg;
            for (uint32_t s = 0; s < cd.count; ++s) {
              const double s0 = sg[s].t0, s1 = sg[s].t1;
              if (s1 < dLo) continue;
              if (s0 > dHi) break;
              for (int m = 0; m < nm; ++m) {
                const double l = std::max(s0, ivs[m].lo), h = std::min(s1, ivs[m].hi);
                if (h > l) emit(u, s0, s1, l, h, true);
              }
              if (!civ.empty()) {
                const double l = std::max(s0, civ.lo), h = std::min(s1, civ.hi);
                if (h > l) emit(u, s0, s1, l, h, false);
              }
            }
          };
#if HC_DEXEL_SIMD
          // Rays with at most one body element: that element and the cutter chord per ray in
          // vectors (rayElements, bit for bit the scalar path's), then each segment against
          // them; the force sums of those hits in vectors too. The other rays (cplx) the
          // scalar way.
          if (kernel != DexelKernel::Scalar && nbq <= 2) {
            const double *bl[2], *bh[2], *cl[kMaxPieces], *chh[kMaxPieces];
            for (int b = 0; b < nbq; ++b) bl[b] = chLo[bq[b]] + kFirst, bh[b] = chHi[bq[b]] + kFirst;
            for (int b = 0; b < ncq; ++b) cl[b] = chLo[cq[b]] + kFirst, chh[b] = chHi[cq[b]] + kFirst;
            const int span = kLast - kFirst + 1;
            double* cplx = kCplx + kFirst;
            if (kernel == DexelKernel::Avx512)
              chords_avx512::rayElements(bl, bh, nbq, cl, chh, ncq, span, rbL, rbH, rcL, rcH, cplx);
            else if (kernel == DexelKernel::Avx2)
              chords_avx2::rayElements(bl, bh, nbq, cl, chh, ncq, span, rbL, rbH, rcL, rcH, cplx);
            else
              chords_sse2::rayElements(bl, bh, nbq, cl, chh, ncq, span, rbL, rbH, rcL, rcH, cplx);
            if constexpr (std::is_same_v<Sink, SumSink>) {
              // The rays of one segment summed in vectors straight from the span's arrays; the
              // hits of rays of several segments, cut as the scalar path does, as two lists
              // (body, cutter; a ray whose hits would not fit goes the scalar way), summed in
              // vectors too; the rest hit by hit.
              SumSink::Portion* portions[2] = {&sink.holder, &sink.cutter};
              const double* elemLo[2] = {rbL, rcL};
              const double* elemHi[2] = {rbH, rcH};
              // Adds a vector kernel's sums (acc: W, P, S, R, depth, hits) and its hits to portion pt.
              auto foldSums = [&](SumSink::Portion& po, int pt, const double* acc, size_t found, double depthMax) {
                po.W += acc[0];
                po.P += Vec3(acc[1], acc[2], acc[3]);
                po.S += acc[4];
                po.R += Vec3(acc[5], acc[6], acc[7]);
                po.depth += acc[8];
                po.hits += size_t(acc[9]);
                res.found += found;
                if (pt == 0) res.bodyHit = true, res.bodyDepthMax = std::max(res.bodyDepthMax, depthMax);
                else res.cutterHit = true, res.cutterDepthMax = std::max(res.cutterDepthMax, depthMax);
              };
              for (int pt = 0; pt < 2; ++pt) {
                SumSink::Portion& po = *portions[pt];
                double acc[10] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
                size_t found = 0;
                double depthMax = 0;
                const double C[3] = {po.C.x(), po.C.y(), po.C.z()};
                const int i0 = c0 + kFirst * stride;
                if (kernel == DexelKernel::Avx512)
                  chords_avx512::accumulateRays<D>(kMlo + kFirst, kMhi + kFirst, elemLo[pt], elemHi[pt], cplx, u0, sp, i0,
                                                   stride, v, C, span, acc, found, depthMax);
                else if (kernel == DexelKernel::Avx2)
                  chords_avx2::accumulateRays<D>(kMlo + kFirst, kMhi + kFirst, elemLo[pt], elemHi[pt], cplx, u0, sp, i0,
                                                 stride, v, C, span, acc, found, depthMax);
                else
                  chords_sse2::accumulateRays<D>(kMlo + kFirst, kMhi + kFirst, elemLo[pt], elemHi[pt], cplx, u0, sp, i0,
                                                 stride, v, C, span, acc, found, depthMax);
                if (found == 0) continue;
                foldSums(po, pt, acc, found, depthMax);
              }
              int nh[2] = {0, 0}, nx = 0;
              double dMax[2] = {0, 0};
              for (int c = 0; c < nr; ++c) {
                const Candidate& cd = cand[c];
                const int x = cd.k - kFirst;
                if (cplx[x] == 0) continue; // done above
                if (cplx[x] == 1 || nh[0] + int(cd.count) > kMaxEntries || nh[1] + int(cd.count) > kMaxEntries) {
                  xray[nx++] = c;
                  continue;
                }
                const double bLo = rbL[x], bHi = rbH[x], cLo = rcL[x], cHi = rcH[x];
                const bool body = bHi > bLo, cut = cHi > cLo;
                if (!body && !cut) continue; // no hit on this ray
                const double u = u0 + (c0 + cd.k * stride + 0.5) * sp;
                auto add = [&](int pt, double s0, double s1, double l, double h) __attribute__((always_inline)) {
                  HitList& hl = hitList[pt];
                  const int at = nh[pt]++;
                  const double tm = 0.5 * (l + h);
                  hl.u[at] = u;
                  hl.tm[at] = tm;
                  hl.dz[at] = h - l;
                  hl.delta[at] = 0.5 * (s0 + s1) - tm;
                  dMax[pt] = std::max(dMax[pt], h - l);
                };
                for (uint32_t s = 0; s < cd.count; ++s) {
                  const double s0 = cd.sg[s].t0, s1 = cd.sg[s].t1;
                  if (s1 < dLo) continue;
                  if (s0 > dHi) break;
                  segmentOverlaps(s0, s1, body, bLo, bHi, cut, cLo, cHi,
                                  [&](int pt, double l, double h) { add(pt, s0, s1, l, h); });
                }
              }
              for (int pt = 0; pt < 2; ++pt) {
                if (nh[pt] == 0) continue;
                HitList& hl = hitList[pt];
                for (int e = nh[pt]; e < nh[pt] + kMaxLanes; ++e) hl.u[e] = hl.tm[e] = hl.dz[e] = hl.delta[e] = 0;
                SumSink::Portion& po = *portions[pt];
                double acc[10] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
                const double C[3] = {po.C.x(), po.C.y(), po.C.z()};
                if (kernel == DexelKernel::Avx512)
                  chords_avx512::accumulateHits<D>(hl.u, hl.tm, hl.dz, hl.delta, v, C, nh[pt], acc);
                else if (kernel == DexelKernel::Avx2)
                  chords_avx2::accumulateHits<D>(hl.u, hl.tm, hl.dz, hl.delta, v, C, nh[pt], acc);
                else
                  chords_sse2::accumulateHits<D>(hl.u, hl.tm, hl.dz, hl.delta, v, C, nh[pt], acc);
                foldSums(po, pt, acc, size_t(nh[pt]), dMax[pt]);
              }
              for (int c = 0; c < nx; ++c) scalarRay(cand[xray[c]]);
            } else {
              for (int c = 0; c < nr; ++c) {
                const Candidate& cd = cand[c];
                const int x = cd.k - kFirst;
                if (cplx[x] == 1) {
                  scalarRay(cd);
                  continue;
                }
                const double bLo = rbL[x], bHi = rbH[x], cLo = rcL[x], cHi = rcH[x];
                const bool body = bHi > bLo, cut = cLo <= cHi;
                if (!body && !cut) continue;
                const double u = u0 + (c0 + cd.k * stride + 0.5) * sp;
                if (cplx[x] == 0) { // one segment, [kMlo, kMhi], inside [dLo, dHi] (pass 1)
                  const double s0 = kMlo[cd.k], s1 = kMhi[cd.k];
                  segmentOverlaps(s0, s1, body, bLo, bHi, cut, cLo, cHi,
                                  [&](int pt, double l, double h) { emit(u, s0, s1, l, h, pt == 0); });
                  continue;
                }
                for (uint32_t s = 0; s < cd.count; ++s) {
                  const double s0 = cd.sg[s].t0, s1 = cd.sg[s].t1;
                  if (s1 < dLo) continue;
                  if (s0 > dHi) break;
                  segmentOverlaps(s0, s1, body, bLo, bHi, cut, cLo, cHi,
                                  [&](int pt, double l, double h) { emit(u, s0, s1, l, h, pt == 0); });
                }
              }
            }
            return;
          }
#endif
          for (int c = 0; c < nr; ++c) scalarRay(cand[c]);
        };
        switch (d) {
        case 0: merge(std::integral_constant<int, 0>{}); break;
        case 1: merge(std::integral_constant<int, 1>{}); break;
        default: merge(std::integral_constant<int, 2>{}); break;
        }
      }
    }
    sink.endFamily(d);
  }
  resOut = res;
  return sink;
}

bool setDexelKernel(DexelKernel kernel) {
  if (kernel > bestKernel()) return false;
  s_dexelKernel.store(kernel, std::memory_order_relaxed);
  return true;
}

DexelKernel dexelKernel() { return s_dexelKernel.load(std::memory_order_relaxed); }

const char* dexelKernelName(DexelKernel kernel) {
  switch (kernel) {
  case DexelKernel::Scalar: return "scalar";
  case DexelKernel::Sse2: return "sse2";
  case DexelKernel::Avx2: return "avx2";
  case DexelKernel::Avx512: return "avx512";
  }
  return "?";
}

DexelQueryResult DexelVolume::interference(const Tool& tool, const Vec3& ref, const Vec3& axis, DexelHit* out,
                                           size_t capacity, int stride) const noexcept {
  DexelQueryResult res;
  const HitSink sink = interferenceImpl(tool, ref, axis, stride, HitSink{out, out ? capacity : 0}, res);
  res.count = sink.count;
  res.truncated = sink.truncated;
  return res;
}

DexelForceSums DexelVolume::interferenceSums(const Tool& tool, const Vec3& ref, const Vec3& axis,
                                             int stride) const noexcept {
  DexelForceSums s;
  if (!(axis.norm() > 0) || !axis.allFinite() || !ref.allFinite()) return s;
  const PortionCentres c = portionCentres(tool, ref, axis);
  SumSink init;
  init.holder.C = c.holder;
  init.cutter.C = c.cutter;
  const SumSink sink = interferenceImpl(tool, ref, axis, stride, init, s.query);
  const SumSink::Portion* portions[2] = {&sink.holder, &sink.cutter};
  for (int k = 0; k < 2; ++k) {
    s.force[k] = portions[k]->force();
    s.moment[k] = portions[k]->totalMoment();
    s.depth[k] = portions[k]->depth;
    s.hits[k] = portions[k]->hits;
  }
  return s;
}

Vec3 DexelForceSums::torqueAbout(const Vec3& pivot) const {
  return (moment[0] + moment[1]) - pivot.cross(force[0] + force[1]);
}

// ==================================================================== removal

double DexelVolume::subtractRay(int d, size_t rayIndex, double a, double b) {
  Family& f = m_fam[d];
  Ray& r = f.rays[rayIndex];
  const float fa = float(a), fb = float(b);
  if (r.count == 0 || !(fb > fa)) return 0;
  DexelSegment* s = f.pool.data() + r.first;
  if (fb <= s[0].t0 || fa >= s[r.count - 1].t1) return 0;
  // Segments overlapping (fa, fb): [k0, k1).
  uint32_t k0 = 0;
  while (k0 < r.count && s[k0].t1 <= fa) ++k0;
  uint32_t k1 = k0;
  while (k1 < r.count && s[k1].t0 < fb) ++k1;
  if (k0 == k1) return 0;
  double removed = 0;
  for (uint32_t k = k0; k < k1; ++k) removed += double(std::min(s[k].t1, fb)) - double(std::max(s[k].t0, fa));
  const bool keepLeft = s[k0].t0 < fa, keepRight = s[k1 - 1].t1 > fb;
  const DexelSegment left{s[k0].t0, fa}, right{fb, s[k1 - 1].t1};
  const uint32_t newCount = r.count - (k1 - k0) + keepLeft + keepRight;
  if (newCount > r.cap) {
    if (newCount > 0xFFFF) return 0; // cannot happen: a cut adds at most one segment
    const uint32_t cap = std::min<uint32_t>(0xFFFF, std::max<uint32_t>(4, 2u * r.cap));
    const uint32_t first = uint32_t(f.pool.size());
    f.pool.resize(f.pool.size() + cap);
    std::copy(f.pool.begin() + r.first, f.pool.begin() + r.first + r.count, f.pool.begin() + first);
    f.garbage += r.cap;
    r.first = first;
    r.cap = uint16_t(cap);
    s = f.pool.data() + r.first;
  }
  // Shift the tail, then write the kept pieces.
  const uint32_t tail = r.count - k1;
  const uint32_t dst = k0 + keepLeft + keepRight;
  if (dst != k1) std::memmove(s + dst, s + k1, tail * sizeof(DexelSegment));
  uint32_t w = k0;
  if (keepLeft) s[w++] = left;
  if (keepRight) s[w++] = right;
  r.count = uint16_t(newCount);
  return removed;
}

double DexelVolume::subtract(int d, int i, int j, double t0, double t1) {
  if (d < 0 || d > 2) return 0;
  const Family& f = m_fam[d];
  if (i < 0 || j < 0 || i >= f.nu || j >= f.nv) return 0;
  return subtractRay(d, size_t(j) * size_t(f.nu) + size_t(i), t0, t1);
}

void DexelVolume::compact(Family& f) {
  std::vector<DexelSegment> pool;
  pool.reserve(f.pool.size() - f.garbage);
  for (Ray& r : f.rays) {
    const uint32_t first = uint32_t(pool.size());
    pool.insert(pool.end(), f.pool.begin() + r.first, f.pool.begin() + r.first + r.count);
    r.first = first;
    r.cap = r.count;
  }
  f.pool.swap(pool);
  f.garbage = 0;
}

template <class IntervalFn>
double DexelVolume::removeConvex(const Box3& box, IntervalFn&& interval) {
  double removed = 0;
  std::vector<std::pair<size_t, Iv>> cuts;
  for (int d = 0; d < 3; ++d) {
    Family& f = m_fam[d];
    if (f.nu == 0) continue;
    Vec3 e = Vec3::Zero();
    e[d] = 1;
    cuts.clear();
    auto tileFn = [&](double, double, double, double, double t0, double t1) {
      return uint32_t(box.max[d] >= t0 && box.min[d] <= t1);
    };
    forRaysIn(d, box, tileFn, [&](int i, int j, const Ray& r, uint32_t) {
      if (double(f.pool[r.first + r.count - 1].t1) < box.min[d] || double(f.pool[r.first].t0) > box.max[d]) return;
      const Vec3 o = rayPoint(d, i, j, 0);
      const Iv iv = interval(o, e);
      if (!iv.empty() && iv.hi > iv.lo) cuts.push_back({size_t(j) * size_t(f.nu) + size_t(i), iv});
    });
    double len = 0;
    for (const auto& [ray, iv] : cuts) len += subtractRay(d, ray, iv.lo, iv.hi);
    removed += len;
    if (f.garbage > 1024 && f.garbage * 2 > f.pool.size()) compact(f);
  }
  const int n = familyCount();
  return n ? removed * m_h * m_h / n : 0.0;
}

double DexelVolume::removeAt(const Tool& tool, const Vec3& ref, const Vec3& axis) {
  const Vec3 a = axis.normalized();
  if (!ref.allFinite() || !a.allFinite()) throw InputError("posture", "non-finite reference point or axis");
  Piece cut[2];
  const int nc = cutterPieces(tool, ref - tool.referenceHeight() * a, a, cut);
  Box3 box;
  for (int k = 0; k < nc; ++k) {
    box.extend(cut[k].box.min);
    box.extend(cut[k].box.max);
  }
  return removeConvex(box, [&](const Vec3& o, const Vec3& e) {
    Iv iv;
    for (int k = 0; k < nc; ++k) iv = hull(iv, pieceInterval(cut[k], o, e));
    return iv;
  });
}

namespace {

Vec3 slerpUnit(const Vec3& a, const Vec3& b, double t) {
  const double c = std::clamp(a.dot(b), -1.0, 1.0);
  const double th = std::acos(c);
  if (th < 1e-9) return (a + t * (b - a)).normalized();
  if (th > kPi - 1e-6) { // opposite: turn about any perpendicular
    const Vec3 p = a.unitOrthogonal();
    return (std::cos(kPi * t) * a + std::sin(kPi * t) * p).normalized();
  }
  const double s = std::sin(th);
  return (std::sin((1 - t) * th) / s * a + std::sin(t * th) / s * b).normalized();
}

// Line interval of the ball-end cutter (capsule from ball centre C to C + (L - r) a, radius r)
// translated from C0 to C1 with the axis a fixed, cut by the higher flute-top plane: the
// parallelogram P = {C0 + x u + y m : x, y in [0,1]} (u = (L - r) a, m = C1 - C0) grown by r
// is the prism over P (|height| <= r) and the capsules around P's four edges.
struct BallSweep {
  Vec3 C0, u, m, a, n, du, dm;
  double r = 0, top = 0;
  bool flat = false; // P has no area: the edge capsules cover the sweep
  BallSweep(const Vec3& c0, const Vec3& c1, const Vec3& axis, double radius, double flankLen)
      : C0(c0), u(flankLen * axis), m(c1 - c0), a(axis), r(radius) {
    top = std::max(c0.dot(axis), c1.dot(axis)) + flankLen;
    const Vec3 nn = u.cross(m);
    flat = !(nn.norm() > 1e-9 * std::max(1e-9, u.norm() * m.norm())) || u.norm() < 1e-12 || m.norm() < 1e-12;
    if (!flat) {
      n = nn.normalized();
      // Dual basis in the plane: du.u = 1, du.m = 0, dm.m = 1, dm.u = 0.
      const double uu = u.dot(u), um = u.dot(m), mm = m.dot(m), det = uu * mm - um * um;
      du = (mm * u - um * m) / det;
      dm = (uu * m - um * u) / det;
    }
  }
  Iv operator()(const Vec3& o, const Vec3& e) const {
    Iv iv = hull(hull(lineCapsule(o, e, C0, C0 + u, r), lineCapsule(o, e, C0 + m, C0 + m + u, r)),
                 hull(lineCapsule(o, e, C0, C0 + m, r), lineCapsule(o, e, C0 + u, C0 + u + m, r)));
    if (!flat) {
      Iv prism = lineSlab(o, e, C0, n, -r, r);
      if (!prism.empty()) prism = meet(prism, lineSlab(o, e, C0, du, 0, 1));
      if (!prism.empty()) prism = meet(prism, lineSlab(o, e, C0, dm, 0, 1));
      iv = hull(iv, prism);
    }
    if (iv.empty()) return iv;
    return meet(iv, lineHalfSpace(o, e, Vec3::Zero(), a, top));
  }
  // The same set less what the ball's own path holds (the capsule around the edge C0 -> C0 + m,
  // which removeSweep removes once for the whole move): the prism, the capsule around the top
  // edge and the cylinders of the two flank edges. Union with that capsule's chord, this chord
  // is operator()'s (the hull of chords of parts of one convex set stays inside its chord).
  Iv flank(const Vec3& o, const Vec3& e) const {
    const double ul = u.norm(), ml = m.norm();
    Iv iv = hull(lineSphere(o, e, C0 + u, r), lineSphere(o, e, C0 + u + m, r));
    if (ul > 1e-12) {
      iv = hull(iv, lineFrustum(o, e, C0, a, ul, r, r));
      iv = hull(iv, lineFrustum(o, e, C0 + m, a, ul, r, r));
    }
    if (ml > 1e-12) iv = hull(iv, lineFrustum(o, e, C0 + u, m / ml, ml, r, r));
    if (!flat) {
      Iv prism = lineSlab(o, e, C0, n, -r, r);
      if (!prism.empty()) prism = meet(prism, lineSlab(o, e, C0, du, 0, 1));
      if (!prism.empty()) prism = meet(prism, lineSlab(o, e, C0, dm, 0, 1));
      iv = hull(iv, prism);
    }
    if (iv.empty()) return iv;
    return meet(iv, lineHalfSpace(o, e, Vec3::Zero(), a, top));
  }
};

// One rotation step of a ball-end sweep: its fixed-axis sweep, its bounds, and the band along
// its axis outside which it holds nothing beyond the ball's path (see removeSweep).
struct BallStep {
  BallSweep sweep;
  Box3 box;
  double bandLo = 0, bandHi = 0; // (x . a) range of the sweep's points outside the ball path
};

} // namespace

// Ball-end sweep with the flute top at least 2r up (L >= 2 r), ray by ray: the ball's path (the
// capsule from ref0 to ref1: the ball centre moves linearly whatever the axis does) is removed
// first, then each rotation step's sweep less that path (BallSweep::flank). A step is skipped
// on a ray when none of the ray's remaining material lies in the step's box and in its band:
// a point of the step's sweep outside the ball path has (x - C0).a >= min(0, m.a) (a point of
// the capsule around c(tau) -> c(tau) + u below c(tau)'s plane is within r of c(tau)), and
// x.a <= the step's flute-top plane. The removed set is the union of the steps' sweeps, as
// before; most rays under the tool cost one capsule chord and a few compares per step.
double DexelVolume::removeBallSweep(const Vec3& ref0, const Vec3& ref1, const Vec3& a0, const Vec3& a1, double r,
                                    double L, int rotSteps) {
  std::vector<BallStep> steps;
  steps.reserve(size_t(rotSteps));
  Box3 all = capsuleBox(ref0, ref1, r);
  for (int k = 0; k < rotSteps; ++k) {
    const double t0 = double(k) / rotSteps, t1 = double(k + 1) / rotSteps;
    const Vec3 a = slerpUnit(a0, a1, 0.5 * (t0 + t1));
    const Vec3 c0 = ref0 + t0 * (ref1 - ref0), c1 = ref0 + t1 * (ref1 - ref0);
    BallStep st{BallSweep(c0, c1, a, r, L - r), {}, 0, 0};
    st.box = capsuleBox(c0, c1, r);
    const Box3 b2 = capsuleBox(c0 + st.sweep.u, c1 + st.sweep.u, r);
    st.box.extend(b2.min);
    st.box.extend(b2.max);
    st.bandLo = c0.dot(a) + std::min(0.0, st.sweep.m.dot(a));
    st.bandHi = st.sweep.top;
    all.extend(st.box.min);
    all.extend(st.box.max);
    steps.push_back(st);
  }
  double removed = 0;
  for (int d = 0; d < 3; ++d) {
    Family& f = m_fam[d];
    if (f.nu == 0) continue;
    const int ku = (d + 1) % 3, kv = (d + 2) % 3;
    Vec3 e = Vec3::Zero();
    e[d] = 1;
    const int i0 = std::max(0, int(std::ceil((all.min[ku] - f.u0) / m_h - 0.5)));
    const int i1 = std::min(f.nu - 1, int(std::floor((all.max[ku] - f.u0) / m_h - 0.5)));
    const int j0 = std::max(0, int(std::ceil((all.min[kv] - f.v0) / m_h - 0.5)));
    const int j1 = std::min(f.nv - 1, int(std::floor((all.max[kv] - f.v0) / m_h - 0.5)));
    double len = 0;
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const size_t idx = size_t(j) * size_t(f.nu) + size_t(i);
        const Ray& ray = f.rays[idx];
        if (ray.count == 0) continue;
        if (double(f.pool[ray.first + ray.count - 1].t1) < all.min[d] || double(f.pool[ray.first].t0) > all.max[d])
          continue;
        const Vec3 o = rayPoint(d, i, j, 0);
        const Iv cap = lineCapsule(o, e, ref0, ref1, r);
        if (!cap.empty() && cap.hi > cap.lo) len += subtractRay(d, idx, cap.lo, cap.hi);
        for (const BallStep& st : steps) {
          if (ray.count == 0) break;
          if (o[ku] < st.box.min[ku] || o[ku] > st.box.max[ku] || o[kv] < st.box.min[kv] || o[kv] > st.box.max[kv])
            continue;
          Iv band = meet(lineSlab(o, e, Vec3::Zero(), st.sweep.a, st.bandLo, st.bandHi), Iv{st.box.min[d], st.box.max[d]});
          if (band.empty()) continue;
          const DexelSegment* sg = f.pool.data() + ray.first;
          bool near = false;
          for (uint32_t q = 0; q < ray.count && !near; ++q)
            near = double(sg[q].t1) > band.lo && double(sg[q].t0) < band.hi;
          if (!near) continue;
          const Iv iv = st.sweep.flank(o, e);
          if (!iv.empty() && iv.hi > iv.lo) len += subtractRay(d, idx, iv.lo, iv.hi);
        }
      }
    removed += len;
    if (f.garbage > 1024 && f.garbage * 2 > f.pool.size()) compact(f);
  }
  const int n = familyCount();
  return n ? removed * m_h * m_h / n : 0.0;
}

double DexelVolume::removeSweep(const Tool& tool, const Vec3& ref0, const Vec3& axis0, const Vec3& ref1,
                                const Vec3& axis1, double tol) {
  if (!ref0.allFinite() || !ref1.allFinite() || !axis0.allFinite() || !axis1.allFinite() || !(axis0.norm() > 0) ||
      !(axis1.norm() > 0))
    throw InputError("posture", "non-finite reference point or zero axis in a sweep");
  if (!(tol > 0)) throw InputError("sweep", "the tolerance must be > 0");
  const Vec3 a0 = axis0.normalized(), a1 = axis1.normalized();
  const double r = tool.radius(), L = tool.fluteLength, hRef = tool.referenceHeight();
  const double theta = std::acos(std::clamp(a0.dot(a1), -1.0, 1.0));
  // Farthest point of the cutting portion from the reference point (rotation lever).
  const double rmax = tool.cutterRadiusAt(L);
  const double lever = tool.kind == CutterKind::Ball
                           ? std::hypot(L - r, r) // the ball turns into itself
                           : std::max(std::hypot(hRef, rmax), std::hypot(L - hRef, rmax));
  // Ball-end: each step keeps its mid axis, at most half a step's turn from the true axis.
  const int rotSteps = theta > 0 ? std::max(1, int(std::ceil(theta * lever / (2 * tol)))) : 1;
  double removed = 0;
  if (tool.kind == CutterKind::Ball) {
    if (L < 2 * r) { // the flute top cuts the ball itself: every step whole (removeConvex)
      for (int k = 0; k < rotSteps; ++k) {
        const double t0 = double(k) / rotSteps, t1 = double(k + 1) / rotSteps;
        const Vec3 a = slerpUnit(a0, a1, 0.5 * (t0 + t1));
        const Vec3 c0 = ref0 + t0 * (ref1 - ref0), c1 = ref0 + t1 * (ref1 - ref0);
        const BallSweep sweep(c0, c1, a, r, std::max(0.0, L - r));
        Box3 box = capsuleBox(c0, c1, r);
        Box3 b2 = capsuleBox(c0 + sweep.u, c1 + sweep.u, r);
        box.extend(b2.min);
        box.extend(b2.max);
        removed += removeConvex(box, sweep);
      }
      return removed;
    }
    return removeBallSweep(ref0, ref1, a0, a1, r, L, rotSteps);
  }
  // Other cutters: static placements; every true placement is within half a step of one, so
  // within move / (2 steps) + theta lever / (2 steps) <= tol.
  const double move = (ref1 - ref0).norm();
  const int steps = std::max(1, int(std::ceil((move + theta * lever) / (2 * tol))));
  if (steps > 10000000) throw InputError("sweep", "the move needs more than 10 million samples at this tolerance");
  for (int k = 0; k <= steps; ++k) {
    const double t = double(k) / steps;
    removed += removeAt(tool, ref0 + t * (ref1 - ref0), slerpUnit(a0, a1, t));
  }
  return removed;
}

} // namespace hc
