// The frustum-triangle signed distance (triangleSdf) against a nested golden-section search of
// the frustum's sdf over the triangle: penetration depths (the root finder over shrunk frusta)
// and separated distances, without and with a cutoff (exact above it, at least the cutoff below
// it), for cylinders and both cone directions, with triangles across the caps (where the depth
// is set by a cap and the shrunk frustum's slab) and through the side.
#include "brute_force.h"
#include "model/collision/frustum_geometry.h"
#include <gtest/gtest.h>
#include <random>

using namespace hc;
using namespace hc::test;

namespace {

struct Case {
  const char* name;
  geom::Frustum f;
};

std::vector<Case> frusta() {
  const Vec3 a = Vec3(0.3, -0.2, 1.0).normalized();
  std::vector<Case> out;
  out.push_back({"cylinder", {Vec3(1, 2, 3), a, 20.0, 3.0, 3.0}});
  out.push_back({"widening cone", {Vec3(-2, 0, 1), a, 15.0, 2.0, 5.0}});
  out.push_back({"narrowing cone", {Vec3(0, 1, -1), a, 12.0, 5.0, 1.0}});
  return out;
}

} // namespace

TEST(TriangleSdf, DepthAndDistanceAgreeWithNestedSearch) {
  std::mt19937_64 rng(20261218);
  std::uniform_real_distribution<double> u(-1.0, 1.0), u01(0.0, 1.0);
  for (const Case& cs : frusta()) {
    SCOPED_TRACE(cs.name);
    const geom::Frustum& f = cs.f;
    const Vec3 e1 = f.a.unitOrthogonal(), e2 = f.a.cross(e1);
    const double rmax = std::max(f.r0, f.r1);
    int inside = 0, capped = 0, outside = 0;
    for (int i = 0; i < 400; ++i) {
      // A triangle around a point near the frustum (within the cap regions for a third of
      // them), of random size and tilt; every sixth nearly parallel to the caps.
      const int kind = i % 3;
      const double h = kind == 0 ? f.len * u01(rng) : (kind == 1 ? 0.0 : f.len) + 2.0 * u(rng);
      const double rho = 1.3 * rmax * u01(rng), phi = 2 * kPi * u01(rng);
      const Vec3 c = f.c0 + h * f.a + rho * (std::cos(phi) * e1 + std::sin(phi) * e2);
      const double size = 0.2 + 6.0 * u01(rng);
      Vec3 n = Vec3(u(rng), u(rng), u(rng)).normalized();
      if (i % 6 == 5) n = (f.a + 0.05 * n).normalized();
      const Vec3 t1 = n.unitOrthogonal(), t2 = n.cross(t1);
      Vec3 v[3];
      for (int k = 0; k < 3; ++k) {
        const double ang = 2 * kPi * (k + 0.3 * u(rng)) / 3.0;
        v[k] = c + size * (0.4 + 0.6 * u01(rng)) * (std::cos(ang) * t1 + std::sin(ang) * t2);
      }
      const double ref =
          minOverTriangle([&](const Vec3& p) { return geom::frustumSdf(f, p); }, v[0], v[1], v[2]);
      const geom::TriangleSdf s = geom::triangleSdf(f, v[0], v[1], v[2]);
      ASSERT_NEAR(s.value, ref, 1e-7) << "triangle " << i;
      // The witness pair realises the value.
      EXPECT_NEAR(geom::frustumSdf(f, s.pointOnTri), s.value, 1e-7) << "triangle " << i;
      // A cutoff above the minimum leaves it exact; below it, the value only stays at or above
      // the cutoff.
      EXPECT_NEAR(geom::triangleSdf(f, v[0], v[1], v[2], ref + 0.05).value, ref, 1e-7) << "triangle " << i;
      EXPECT_GE(geom::triangleSdf(f, v[0], v[1], v[2], ref - 0.05).value, ref - 0.05 - 1e-7) << "triangle " << i;
      if (ref < 0) {
        ++inside;
        capped += kind != 0;
      } else {
        ++outside;
      }
    }
    // Both outcomes, and depths set near the caps, are exercised.
    EXPECT_GT(inside, 60);
    EXPECT_GT(capped, 20);
    EXPECT_GT(outside, 60);
  }
}
