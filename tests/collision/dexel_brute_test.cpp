// Dexel interference and ball-end sweep removal against brute force: every ray of every family
// is tested, with chords found by a 1D convex search on the tool's own profile (Tool::
// cutterRadiusAt, Tool::bodySegments) or on the distance to the swept parallelogram, not by
// the closed forms under test.
#include "model/collision/dexel_volume.h"
#include "model/geom/shapes.h"
#include <gtest/gtest.h>
#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <random>
#include <tuple>
#include <vector>

using namespace hc;

namespace {

struct Chord {
  double lo = 0, hi = -1;
  bool empty() const { return !(hi > lo); }
};

// The zero sublevel set of a function convex on [t0, t1]: golden section for its minimum, then
// bisection for both ends.
Chord convexChord(const std::function<double(double)>& phi, double t0, double t1) {
  if (!(t1 > t0)) return {};
  const double g = 0.5 * (std::sqrt(5.0) - 1);
  double a = t0, b = t1, x1 = b - g * (b - a), x2 = a + g * (b - a), f1 = phi(x1), f2 = phi(x2);
  for (int k = 0; k < 120; ++k) {
    if (f1 < f2) {
      b = x2; x2 = x1; f2 = f1; x1 = b - g * (b - a); f1 = phi(x1);
    } else {
      a = x1; x1 = x2; f1 = f2; x2 = a + g * (b - a); f2 = phi(x2);
    }
  }
  const double tm = 0.5 * (a + b);
  if (phi(tm) > 0) return {};
  auto edge = [&](double in, double out) {
    if (phi(out) <= 0) return out;
    for (int k = 0; k < 80; ++k) {
      const double m = 0.5 * (in + out);
      (phi(m) <= 0 ? in : out) = m;
    }
    return in;
  };
  return {edge(tm, t0), edge(tm, t1)};
}

// t range of the line o + t e (e a unit axis vector) with s0 <= (p - base).a <= s1.
Chord slabRange(const Vec3& o, const Vec3& e, const Vec3& base, const Vec3& a, double s0, double s1, double t0,
                double t1) {
  const double q0 = (o - base).dot(a), qe = e.dot(a);
  if (std::abs(qe) < 1e-12) return (q0 >= s0 && q0 <= s1) ? Chord{t0, t1} : Chord{};
  double x0 = (s0 - q0) / qe, x1 = (s1 - q0) / qe;
  if (x0 > x1) std::swap(x0, x1);
  return {std::max(t0, x0), std::min(t1, x1)};
}

// The chord of a solid of revolution about axis a from base: heights s in [s0, s1], radius
// R(s) concave (so rho - R(s) is convex along a line inside the slab), R <= rmax.
Chord revolutionChord(const Vec3& o, const Vec3& e, const Vec3& base, const Vec3& a, double s0, double s1,
                      const std::function<double(double)>& R, double rmax, double t0, double t1) {
  const Chord slab = slabRange(o, e, base, a, s0, s1, t0, t1);
  if (slab.empty()) return {};
  // Sound quick reject: the line misses the bounding sphere of the solid.
  const Vec3 mid = base + 0.5 * (s0 + s1) * a, w = o - mid;
  if ((w - w.dot(e) * e).norm() > 0.5 * (s1 - s0) + rmax) return {};
  return convexChord(
      [&](double t) {
        const Vec3 w = o + t * e - base;
        const double s = std::clamp(w.dot(a), s0, s1);
        return (w - w.dot(a) * a).norm() - R(s);
      },
      slab.lo, slab.hi);
}

struct BruteHit {
  double lo, hi, s0, s1; // the chord part inside the segment [s0, s1]
};

// Brute-force hits of every ray: key (family, i, j, holder) -> hits sorted along the ray.
using HitMap = std::map<std::tuple<int, int, int, bool>, std::vector<BruteHit>>;

HitMap bruteInterference(const DexelVolume& vol, const Tool& tool, const Vec3& ref, const Vec3& axisIn) {
  const Vec3 a = axisIn.normalized();
  const Vec3 tip = ref - tool.referenceHeight() * a;
  const std::vector<BodySegment> body = tool.bodySegments();
  HitMap out;
  for (int d = 0; d < 3; ++d) {
    const double t0 = vol.area().min[d] - 1, t1 = vol.area().max[d] + 1;
    Vec3 e = Vec3::Zero();
    e[d] = 1;
    for (int j = 0; j < vol.nv(d); ++j)
      for (int i = 0; i < vol.nu(d); ++i) {
        size_t n = 0;
        const DexelSegment* sg = vol.segments(d, i, j, n);
        if (n == 0) continue;
        const Vec3 o = vol.rayPoint(d, i, j, 0);
        std::vector<Chord> chords;
        for (const BodySegment& b : body) {
          const double k = (b.r1 - b.r0) / (b.s1 - b.s0);
          const Chord c = revolutionChord(o, e, tip, a, b.s0, b.s1, [&](double s) { return b.r0 + k * (s - b.s0); },
                                          std::max(b.r0, b.r1), t0, t1);
          if (!c.empty()) chords.push_back(c);
        }
        std::sort(chords.begin(), chords.end(), [](const Chord& x, const Chord& y) { return x.lo < y.lo; });
        std::vector<Chord> merged;
        for (const Chord& c : chords) {
          if (!merged.empty() && c.lo <= merged.back().hi + 1e-9) merged.back().hi = std::max(merged.back().hi, c.hi);
          else merged.push_back(c);
        }
        const Chord cut = revolutionChord(o, e, tip, a, 0, tool.fluteLength,
                                          [&](double s) { return tool.cutterRadiusAt(s); }, tool.maxRadius(), t0, t1);
        for (size_t q = 0; q < n; ++q) {
          const double s0 = sg[q].t0, s1 = sg[q].t1;
          for (const Chord& c : merged) {
            const double lo = std::max(s0, c.lo), hi = std::min(s1, c.hi);
            if (hi > lo) out[{d, i, j, true}].push_back({lo, hi, s0, s1});
          }
          if (!cut.empty()) {
            const double lo = std::max(s0, cut.lo), hi = std::min(s1, cut.hi);
            if (hi > lo) out[{d, i, j, false}].push_back({lo, hi, s0, s1});
          }
        }
      }
  }
  return out;
}

// A block with holes: every ray of a box loses two intervals, so rays hold up to three segments.
DexelVolume holedBlock(double h) {
  DexelVolume v = DexelVolume::box(Box3{Vec3(-12, -12, -14), Vec3(12, 12, 0)}, {h, true});
  for (int d = 0; d < 3; ++d)
    for (int j = 0; j < v.nv(d); ++j)
      for (int i = 0; i < v.nu(d); ++i) {
        const double w = 0.37 * i + 0.61 * j;
        v.subtract(d, i, j, -9 + std::sin(w), -7.5 + std::sin(w));
        v.subtract(d, i, j, 3 + std::cos(w), 5 + std::cos(w));
      }
  return v;
}

} // namespace

// Random postures of every cutter kind into a holed block: each ray's hits (depth, mid point,
// centre) match the brute force, and the force sums match those of the brute-force hits.
TEST(DexelBrute, InterferenceMatchesEveryRayOnRandomPostures) {
  const DexelVolume vol = holedBlock(0.5);
  const char* specs[] = {"ball:d=6,flute=12,shank=10,holder=16x8,clearance=0.2",
                         "flat:d=5,flute=6,shank=8,shankd=4,holder=12x6",
                         "bull:d=8,rc=1.5,flute=5,shank=8,holder=14x6,clearance=0.3",
                         "taper:d=3,angle=8,flute=10,shank=6,holder=12x8"};
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> U(-1, 1);
  int postures = 0;
  size_t totalHits = 0;
  for (const char* spec : specs) {
    const Tool tool = parseToolSpec(spec);
    for (int p = 0; p < 3; ++p) {
      // Axis: random within 75 deg of +z; one posture per tool along a grid axis exactly.
      Vec3 axis = p == 0 ? Vec3(0, 0, 1) : Vec3(U(rng), U(rng), 1.2 + 0.5 * U(rng)).normalized();
      if (p == 0 && tool.kind == CutterKind::Flat) axis = Vec3(1, 0, 0.0); // across x rays, along x
      const Vec3 ref(4 * U(rng), 4 * U(rng), -4 + 3 * U(rng));
      const HitMap want = bruteInterference(vol, tool, ref, axis);
      std::vector<DexelHit> hits(200000);
      const DexelQueryResult r = vol.interference(tool, ref, axis, hits.data(), hits.size());
      ASSERT_FALSE(r.truncated);
      HitMap got;
      for (size_t k = 0; k < r.count; ++k) {
        const DexelHit& h = hits[k];
        const int d = h.family;
        const Vec3 o = h.mid;
        const int i = int(std::lround((o[(d + 1) % 3] - vol.area().min[(d + 1) % 3]) / vol.spacing() - 0.5));
        const int j = int(std::lround((o[(d + 2) % 3] - vol.area().min[(d + 2) % 3]) / vol.spacing() - 0.5));
        const double half = 0.5 * h.depth;
        got[{d, i, j, h.holder}].push_back({h.mid[d] - half, h.mid[d] + half, 2 * h.centre[d], 0});
      }
      size_t n = 0;
      for (const auto& [key, list] : want) {
        n += list.size();
        const auto it = got.find(key);
        ASSERT_NE(it, got.end()) << spec << " posture " << p << " family " << std::get<0>(key) << " ray "
                                 << std::get<1>(key) << "," << std::get<2>(key) << " holder " << std::get<3>(key);
        ASSERT_EQ(it->second.size(), list.size()) << spec << " posture " << p;
        for (size_t q = 0; q < list.size(); ++q) {
          EXPECT_NEAR(it->second[q].lo, list[q].lo, 1e-6) << spec << " posture " << p;
          EXPECT_NEAR(it->second[q].hi, list[q].hi, 1e-6) << spec << " posture " << p;
          EXPECT_NEAR(it->second[q].s0, list[q].s0 + list[q].s1, 1e-9) << "centre of the segment";
        }
      }
      EXPECT_EQ(got.size(), want.size()) << spec << " posture " << p << ": hits where brute force finds none";
      EXPECT_EQ(r.found, n) << spec << " posture " << p;
      totalHits += n;

      // Force sums (eqs. 9-11) of the brute-force hits against interferenceSums.
      const PortionCentres c = portionCentres(tool, ref, axis);
      Vec3 F[2] = {Vec3::Zero(), Vec3::Zero()}, M[2] = {Vec3::Zero(), Vec3::Zero()};
      double D[2] = {0, 0};
      for (const auto& [key, list] : want) {
        const int d = std::get<0>(key), i = std::get<1>(key), j = std::get<2>(key);
        const int portion = std::get<3>(key) ? 0 : 1;
        for (const BruteHit& bh : list) {
          const Vec3 mid = vol.rayPoint(d, i, j, 0.5 * (bh.lo + bh.hi));
          const Vec3 centre = vol.rayPoint(d, i, j, 0.5 * (bh.s0 + bh.s1));
          const Vec3 dir = ((portion == 0 ? c.holder : c.cutter) - mid).normalized();
          const Vec3 f = (bh.hi - bh.lo) * dir;
          F[portion] += f;
          M[portion] += centre.cross(f);
          D[portion] += bh.hi - bh.lo;
        }
      }
      const DexelForceSums s = vol.interferenceSums(tool, ref, axis);
      EXPECT_EQ(s.query.found, n);
      EXPECT_EQ(s.query.count, 0u);
      for (int k = 0; k < 2; ++k) {
        const double scale = 1 + D[k];
        EXPECT_NEAR(s.depth[k], D[k], 1e-6 * scale) << spec << " portion " << k;
        EXPECT_LT((s.force[k] - F[k]).norm(), 1e-6 * scale) << spec << " portion " << k;
        EXPECT_LT((s.moment[k] - M[k]).norm(), 1e-6 * scale * 50) << spec << " portion " << k;
      }
      const Vec3 pivot = ref + tool.totalLength() * axis.normalized();
      const Vec3 T = (M[0] + M[1]) - pivot.cross(F[0] + F[1]);
      EXPECT_LT((s.torqueAbout(pivot) - T).norm(), 1e-5 * (1 + T.norm())) << spec;
      ++postures;
    }
  }
  EXPECT_EQ(postures, 12);
  EXPECT_GT(totalHits, 5000u); // the postures do reach material
}

// The stride-2 level of detail through the new traversal: the same sums as the stride-1 hits of
// the even rays.
TEST(DexelBrute, SumsEqualTheSumOfTheListedHits) {
  const DexelVolume vol = holedBlock(0.25);
  const Tool tool = parseToolSpec("ball:d=6,flute=12,shank=10,holder=16x8,clearance=0.2");
  const Vec3 ref(0.3, -0.2, -10), axis = Vec3(0.4, -0.3, 1).normalized();
  std::vector<DexelHit> hits(400000);
  for (int stride : {1, 2}) {
    const DexelQueryResult r = vol.interference(tool, ref, axis, hits.data(), hits.size(), stride);
    ASSERT_FALSE(r.truncated);
    ASSERT_TRUE(r.bodyHit);
    const PortionCentres c = portionCentres(tool, ref, axis);
    Vec3 F[2] = {Vec3::Zero(), Vec3::Zero()}, M[2] = {Vec3::Zero(), Vec3::Zero()};
    size_t N[2] = {0, 0};
    for (size_t k = 0; k < r.count; ++k) {
      const int portion = hits[k].holder ? 0 : 1;
      const Vec3 f = hits[k].depth * ((portion == 0 ? c.holder : c.cutter) - hits[k].mid).normalized();
      F[portion] += f;
      M[portion] += hits[k].centre.cross(f);
      ++N[portion];
    }
    const DexelForceSums s = vol.interferenceSums(tool, ref, axis, stride);
    EXPECT_EQ(s.query.found, r.found);
    EXPECT_EQ(s.query.raysVisited, r.raysVisited);
    EXPECT_DOUBLE_EQ(s.query.bodyDepthMax, r.bodyDepthMax);
    for (int k = 0; k < 2; ++k) {
      EXPECT_EQ(s.hits[k], N[k]);
      EXPECT_LT((s.force[k] - F[k]).norm(), 1e-9 * (1 + F[k].norm()));
      EXPECT_LT((s.moment[k] - M[k]).norm(), 1e-9 * (1 + M[k].norm()));
    }
  }
}

// The row kernels (scalar, SSE2, AVX2, AVX-512, as far as the CPU runs them) give the same hits bit for
// bit and the same force sums to rounding, at stride 1 and 2, on random postures of every cutter kind, including
// deep ones (the holder buried, axes near horizontal); the deep ones also against brute force.
TEST(DexelBrute, RowKernelsAgreeBitForBitAndDeepPosturesMatchBruteForce) {
  const DexelVolume vol = holedBlock(0.5);
  const char* specs[] = {"ball:d=6,flute=12,shank=10,holder=16x8,clearance=0.2",
                         "flat:d=5,flute=6,shank=8,shankd=4,holder=12x6",
                         "bull:d=8,rc=1.5,flute=5,shank=8,holder=14x6,clearance=0.3",
                         "taper:d=3,angle=8,flute=10,shank=6,holder=12x8"};
  const DexelKernel best = dexelKernel();
  std::vector<DexelKernel> kernels;
  for (DexelKernel k : {DexelKernel::Scalar, DexelKernel::Sse2, DexelKernel::Avx2, DexelKernel::Avx512})
    if (setDexelKernel(k)) kernels.push_back(k);
  ASSERT_TRUE(setDexelKernel(best));
  ASSERT_FALSE(kernels.empty());
  EXPECT_EQ(kernels.front(), DexelKernel::Scalar);
  std::mt19937_64 rng(2026);
  std::uniform_real_distribution<double> U(-1, 1);
  size_t compared = 0, deepHits = 0;
  for (const char* spec : specs) {
    const Tool tool = parseToolSpec(spec);
    for (int p = 0; p < 4; ++p) {
      // p 0, 1: near the top, axis within 75 deg of +z; p 2, 3: deep, the axis tilted 60-85 deg
      // so that the shank and holder lie across the block.
      const bool deep = p >= 2;
      Vec3 axis = Vec3(U(rng), U(rng), 1.2 + 0.5 * U(rng)).normalized();
      if (deep) {
        const double tilt = deg2rad(72.5 + 12.5 * U(rng)), az = kPi * U(rng);
        axis = Vec3(std::sin(tilt) * std::cos(az), std::sin(tilt) * std::sin(az), std::cos(tilt));
      }
      const Vec3 ref = deep ? Vec3(3 * U(rng), 3 * U(rng), -5 + U(rng)) : Vec3(4 * U(rng), 4 * U(rng), -4 + 3 * U(rng));
      for (int stride : {1, 2}) {
        std::vector<std::vector<DexelHit>> lists;
        std::vector<DexelForceSums> sums;
        for (DexelKernel k : kernels) {
          ASSERT_TRUE(setDexelKernel(k));
          std::vector<DexelHit> hits(200000);
          const DexelQueryResult r = vol.interference(tool, ref, axis, hits.data(), hits.size(), stride);
          ASSERT_FALSE(r.truncated);
          hits.resize(r.count);
          lists.push_back(hits);
          sums.push_back(vol.interferenceSums(tool, ref, axis, stride));
          EXPECT_EQ(sums.back().query.found, r.found);
        }
        ASSERT_TRUE(setDexelKernel(best));
        for (size_t k = 1; k < kernels.size(); ++k) {
          const char* name = dexelKernelName(kernels[k]);
          ASSERT_EQ(lists[k].size(), lists[0].size()) << spec << " posture " << p << " " << name;
          for (size_t q = 0; q < lists[0].size(); ++q) {
            const DexelHit &a = lists[0][q], &b = lists[k][q];
            ASSERT_TRUE(a.centre == b.centre && a.mid == b.mid && a.depth == b.depth && a.holder == b.holder &&
                        a.family == b.family)
                << spec << " posture " << p << " stride " << stride << " " << name << " hit " << q;
          }
          // The vector kernels add the hits' terms in another order (per lane, then the lanes):
          // the same sums to rounding, as the list against the sums below.
          for (int portion = 0; portion < 2; ++portion) {
            const DexelForceSums &a = sums[0], &b = sums[k];
            EXPECT_EQ(b.hits[portion], a.hits[portion]) << name;
            EXPECT_NEAR(b.depth[portion], a.depth[portion], 1e-12 * (1 + a.depth[portion])) << name;
            EXPECT_LT((b.force[portion] - a.force[portion]).norm(), 1e-9 * (1 + a.force[portion].norm())) << name;
            EXPECT_LT((b.moment[portion] - a.moment[portion]).norm(), 1e-9 * (1 + a.moment[portion].norm())) << name;
          }
          EXPECT_EQ(sums[k].query.found, sums[0].query.found) << name;
          EXPECT_EQ(sums[k].query.bodyDepthMax, sums[0].query.bodyDepthMax) << name;
          EXPECT_EQ(sums[k].query.cutterDepthMax, sums[0].query.cutterDepthMax) << name;
          EXPECT_EQ(sums[k].query.raysVisited, sums[0].query.raysVisited) << name;
          ++compared;
        }
      }
      if (!deep) continue;
      // Deep: every ray's hits against brute force (depth, mid point and element centre).
      const HitMap want = bruteInterference(vol, tool, ref, axis);
      std::vector<DexelHit> hits(200000);
      const DexelQueryResult r = vol.interference(tool, ref, axis, hits.data(), hits.size());
      ASSERT_FALSE(r.truncated);
      EXPECT_TRUE(r.bodyHit) << spec << " posture " << p << ": the deep posture must bury the body";
      HitMap got;
      for (size_t k = 0; k < r.count; ++k) {
        const DexelHit& h = hits[k];
        const int d = h.family;
        const int i = int(std::lround((h.mid[(d + 1) % 3] - vol.area().min[(d + 1) % 3]) / vol.spacing() - 0.5));
        const int j = int(std::lround((h.mid[(d + 2) % 3] - vol.area().min[(d + 2) % 3]) / vol.spacing() - 0.5));
        got[{d, i, j, h.holder}].push_back({h.mid[d] - 0.5 * h.depth, h.mid[d] + 0.5 * h.depth, 2 * h.centre[d], 0});
      }
      size_t n = 0;
      for (const auto& [key, list] : want) {
        n += list.size();
        const auto it = got.find(key);
        ASSERT_NE(it, got.end()) << spec << " deep posture " << p << " family " << std::get<0>(key);
        ASSERT_EQ(it->second.size(), list.size()) << spec << " deep posture " << p;
        for (size_t q = 0; q < list.size(); ++q) {
          EXPECT_NEAR(it->second[q].lo, list[q].lo, 1e-6) << spec << " deep posture " << p;
          EXPECT_NEAR(it->second[q].hi, list[q].hi, 1e-6) << spec << " deep posture " << p;
          EXPECT_NEAR(it->second[q].s0, list[q].s0 + list[q].s1, 1e-9) << "centre of the segment";
        }
      }
      EXPECT_EQ(got.size(), want.size()) << spec << " deep posture " << p;
      EXPECT_EQ(r.found, n) << spec << " deep posture " << p;
      deepHits += n;
    }
  }
  EXPECT_EQ(compared, 4u * 4u * 2u * (kernels.size() - 1));
  EXPECT_GT(deepHits, 8000u); // the deep postures do bury the tool
}

// Rays of many segments (a comb: every ray of a box loses 30 short intervals) overflow the
// vector path's per-chunk hit lists, so whole rays go the scalar way: still the same hits bit for
// bit and the same sums to rounding as the scalar kernel, and the hits match brute force.
TEST(DexelBrute, RowKernelsAgreeOnRaysOfManySegments) {
  DexelVolume vol = DexelVolume::box(Box3{Vec3(-12, -12, -14), Vec3(12, 12, 0)}, {0.5, true});
  for (int d = 0; d < 3; ++d)
    for (int j = 0; j < vol.nv(d); ++j)
      for (int i = 0; i < vol.nu(d); ++i)
        for (int q = 0; q < 30; ++q) {
          const double t = -13 + 0.8 * q + 0.05 * std::sin(0.3 * i + 0.7 * j);
          vol.subtract(d, i, j, t, t + 0.3);
        }
  size_t n = 0;
  vol.segments(2, 10, 10, n);
  ASSERT_GE(n, 17u); // the z rays span 14 mm: 18 holes inside
  // A wide holder (40 mm) across the comb, its middle at (0.5, -0.3, -7): dozens of rays per row
  // with a dozen hits each.
  const Tool tool = parseToolSpec("ball:d=6,flute=12,shank=10,holder=40x12,clearance=0.2");
  const Vec3 axis = Vec3(0.8, 0.3, 0.5).normalized(), ref = Vec3(0.5, -0.3, -7) - 25 * axis;
  const DexelKernel best = dexelKernel();
  ASSERT_TRUE(setDexelKernel(DexelKernel::Scalar));
  std::vector<DexelHit> want(400000), got(400000);
  const DexelQueryResult rw = vol.interference(tool, ref, axis, want.data(), want.size());
  const DexelForceSums sw = vol.interferenceSums(tool, ref, axis);
  ASSERT_TRUE(setDexelKernel(best));
  ASSERT_FALSE(rw.truncated);
  EXPECT_GT(rw.found, 5000u);
  const DexelQueryResult rg = vol.interference(tool, ref, axis, got.data(), got.size());
  ASSERT_EQ(rg.count, rw.count);
  for (size_t k = 0; k < rw.count; ++k)
    ASSERT_TRUE(got[k].centre == want[k].centre && got[k].mid == want[k].mid && got[k].depth == want[k].depth &&
                got[k].holder == want[k].holder && got[k].family == want[k].family)
        << "hit " << k;
  const DexelForceSums sg = vol.interferenceSums(tool, ref, axis);
  EXPECT_EQ(sg.query.found, sw.query.found);
  for (int portion = 0; portion < 2; ++portion) {
    EXPECT_EQ(sg.hits[portion], sw.hits[portion]);
    EXPECT_LT((sg.force[portion] - sw.force[portion]).norm(), 1e-9 * (1 + sw.force[portion].norm()));
    EXPECT_LT((sg.moment[portion] - sw.moment[portion]).norm(), 1e-9 * (1 + sw.moment[portion].norm()));
  }
  // And the hits are the brute force's.
  const HitMap brute = bruteInterference(vol, tool, ref, axis);
  size_t nb = 0;
  for (const auto& [key, list] : brute) nb += list.size();
  EXPECT_EQ(rg.found, nb);
}

// ==================================================================== sweeps

namespace {

// Distance from x to the parallelogram {C0 + s u + t m : s, t in [0, 1]}.
double parallelogramDistance(const Vec3& x, const Vec3& C0, const Vec3& u, const Vec3& m) {
  auto segDist = [&](const Vec3& A, const Vec3& B) {
    const Vec3 ab = B - A;
    const double l2 = ab.squaredNorm();
    const double t = l2 > 0 ? std::clamp((x - A).dot(ab) / l2, 0.0, 1.0) : 0.0;
    return (x - (A + t * ab)).norm();
  };
  const double uu = u.dot(u), um = u.dot(m), mm = m.dot(m), det = uu * mm - um * um;
  if (det > 1e-12 * uu * mm && det > 0) {
    const Vec3 w = x - C0;
    const double bu = w.dot(u), bm = w.dot(m);
    const double s = (mm * bu - um * bm) / det, t = (uu * bm - um * bu) / det;
    if (s >= 0 && s <= 1 && t >= 0 && t <= 1) return (w - s * u - t * m).norm();
  }
  return std::min({segDist(C0, C0 + u), segDist(C0 + m, C0 + m + u), segDist(C0, C0 + m), segDist(C0 + u, C0 + u + m)});
}

Vec3 slerp(const Vec3& a, const Vec3& b, double t) {
  const double th = std::acos(std::clamp(a.dot(b), -1.0, 1.0));
  if (th < 1e-9) return (a + t * (b - a)).normalized();
  return ((std::sin((1 - t) * th) * a + std::sin(t * th) * b) / std::sin(th)).normalized();
}

// removeSweep's documented ball-end decomposition, brute force on every ray: steps of at most
// 2 tol / lever turn (lever = hypot(L - r, r)), each the capsule from the ball centre to the
// flute top minus r, at the step's mid axis, translated along the step, cut by the higher
// flute-top plane; a ray loses the union of the steps' chords. Returns the removed length per
// ray (family, i, j).
std::map<std::tuple<int, int, int>, double> bruteBallSweep(const DexelVolume& vol, const Tool& tool, const Vec3& p0,
                                                           const Vec3& a0in, const Vec3& p1, const Vec3& a1in,
                                                           double tol) {
  const Vec3 a0 = a0in.normalized(), a1 = a1in.normalized();
  const double r = tool.radius(), L = tool.fluteLength;
  const double theta = std::acos(std::clamp(a0.dot(a1), -1.0, 1.0));
  const int steps = theta > 0 ? std::max(1, int(std::ceil(theta * std::hypot(L - r, r) / (2 * tol)))) : 1;
  struct Step {
    Vec3 c0, u, m, a;
    double top;
  };
  std::vector<Step> st;
  for (int k = 0; k < steps; ++k) {
    const double t0 = double(k) / steps, t1 = double(k + 1) / steps;
    const Vec3 a = slerp(a0, a1, 0.5 * (t0 + t1));
    const Vec3 c0 = p0 + t0 * (p1 - p0), c1 = p0 + t1 * (p1 - p0);
    st.push_back({c0, (L - r) * a, c1 - c0, a, std::max(c0.dot(a), c1.dot(a)) + L - r});
  }
  std::map<std::tuple<int, int, int>, double> out;
  for (int d = 0; d < 3; ++d) {
    Vec3 e = Vec3::Zero();
    e[d] = 1;
    const double T0 = vol.area().min[d] - 1, T1 = vol.area().max[d] + 1;
    for (int j = 0; j < vol.nv(d); ++j)
      for (int i = 0; i < vol.nu(d); ++i) {
        size_t n = 0;
        const DexelSegment* sg = vol.segments(d, i, j, n);
        if (n == 0) continue;
        const Vec3 o = vol.rayPoint(d, i, j, 0);
        std::vector<Chord> chords;
        for (const Step& s : st) {
          // Inside the flute-top half-space: t with (o + t e).a <= top.
          double lo = T0, hi = T1;
          if (std::abs(s.a[d]) < 1e-12) {
            if (o.dot(s.a) > s.top) continue;
          } else if (s.a[d] > 0) {
            hi = std::min(hi, (s.top - o.dot(s.a)) / s.a[d]);
          } else {
            lo = std::max(lo, (s.top - o.dot(s.a)) / s.a[d]);
          }
          // Sound quick reject: the line misses the sweep's bounding sphere.
          const Vec3 w = o - (s.c0 + 0.5 * (s.u + s.m));
          if ((w - w.dot(e) * e).norm() > 0.5 * (s.u.norm() + s.m.norm()) + r) continue;
          const Chord c =
              convexChord([&](double t) { return parallelogramDistance(o + t * e, s.c0, s.u, s.m) - r; }, lo, hi);
          if (!c.empty()) chords.push_back(c);
        }
        std::sort(chords.begin(), chords.end(), [](const Chord& x, const Chord& y) { return x.lo < y.lo; });
        double removed = 0;
        double reach = -kInf; // union of the chords, intersected with the ray's material
        for (const Chord& c : chords) {
          const double lo = std::max(c.lo, reach);
          if (c.hi <= lo) continue;
          for (size_t q = 0; q < n; ++q) removed += std::max(0.0, std::min(double(sg[q].t1), c.hi) - std::max(double(sg[q].t0), lo));
          reach = c.hi;
        }
        if (removed > 0) out[{d, i, j}] = removed;
      }
  }
  return out;
}

double rayLength(const DexelVolume& v, int d, int i, int j) {
  size_t n = 0;
  const DexelSegment* s = v.segments(d, i, j, n);
  double len = 0;
  for (size_t q = 0; q < n; ++q) len += double(s[q].t1) - double(s[q].t0);
  return len;
}

} // namespace

// Ball-end sweeps (fixed axis, turning, a pure turn, a plunge along the axis, and a short flute
// that cuts the ball) in a holed block: every ray loses what the brute-force decomposition says.
TEST(DexelBrute, BallSweepRemovalMatchesEveryRay) {
  struct Move {
    const char* spec;
    Vec3 p0, a0, p1, a1;
    double tol;
  };
  // The block's top is z = 0 and its bottom -14: the flute tops stay inside it.
  const Move moves[] = {
      {"ball:d=6,flute=12,shank=10", Vec3(-5, -2, -9.5), Vec3(0.2, 0.1, 1), Vec3(4, 3, -10.5), Vec3(0.2, 0.1, 1), 0.05},
      {"ball:d=6,flute=12,shank=10", Vec3(-5, -2, -9), Vec3(0.3, 0, 1), Vec3(4, 3, -10.5), Vec3(-0.2, 0.4, 1), 0.2},
      {"ball:d=5,flute=10,shank=10", Vec3(1, 1, -8), Vec3(0, 0, 1), Vec3(1, 1, -8), Vec3(0.5, 0, 1), 0.05},
      {"ball:d=4,flute=10,shank=10", Vec3(2, -3, -4), Vec3(0.1, 0.2, 1), Vec3(2, -3, -4) - 4 * Vec3(0.1, 0.2, 1).normalized(),
       Vec3(0.1, 0.2, 1), 0.05},
      {"ball:d=6,flute=4,shank=10", Vec3(-4, 0, -3), Vec3(0, 0.3, 1), Vec3(3, 1, -4), Vec3(0.3, 0, 1), 0.05},
  };
  int tested = 0;
  for (const Move& mv : moves) {
    DexelVolume vol = holedBlock(0.5);
    const DexelVolume before = vol;
    const Tool tool = parseToolSpec(mv.spec);
    const auto want = bruteBallSweep(vol, tool, mv.p0, mv.a0, mv.p1, mv.a1, mv.tol);
    const double removed = vol.removeSweep(tool, mv.p0, mv.a0, mv.p1, mv.a1, mv.tol);
    double wantTotal = 0;
    for (int d = 0; d < 3; ++d)
      for (int j = 0; j < vol.nv(d); ++j)
        for (int i = 0; i < vol.nu(d); ++i) {
          const double lost = rayLength(before, d, i, j) - rayLength(vol, d, i, j);
          const auto it = want.find({d, i, j});
          const double w = it == want.end() ? 0.0 : it->second;
          wantTotal += w;
          ASSERT_NEAR(lost, w, 2e-5) << mv.spec << " family " << d << " ray " << i << "," << j;
        }
    EXPECT_GT(wantTotal, 50.0) << mv.spec;
    EXPECT_NEAR(removed, wantTotal * 0.25 / 3, 1e-6 * wantTotal) << mv.spec; // h^2 / 3 families
    // Idempotent.
    EXPECT_EQ(vol.removeSweep(tool, mv.p0, mv.a0, mv.p1, mv.a1, mv.tol), 0.0) << mv.spec;
    ++tested;
  }
  EXPECT_EQ(tested, 5);
}
