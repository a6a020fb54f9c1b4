#pragma once
// Sphere-versus-triangle geometry for the haptic proxy: closest points and continuous motion
// (time of impact of a moving sphere). Pure functions, no allocation. Units mm.
#include "model/core/types.h"
#include "model/geom/closest_point.h" // closestPointOnTriangle

namespace hc {

// A moving sphere's first contact with a triangle.
struct SweepHit {
  bool hit = false;
  double t = 1;             // fraction of the motion at first contact, in [0, 1]
  Vec3 normal = Vec3::UnitZ(); // unit contact normal at contact, from the triangle toward the centre
};

// Sphere of radius r whose centre moves from p to p + d: the first t in [0, 1] at which its
// distance to the triangle becomes r while approaching. A sphere that starts closer than r and
// moves closer reports t = 0; one that moves away (or parallel) reports no hit. Continuous
// (no tunnelling for any |d|): the centre's segment is tested against the triangle's offset
// volume (two offset faces, three edge cylinders, three corner spheres).
SweepHit sweepSphereTriangle(const Vec3& p, const Vec3& d, double r, const Vec3& a, const Vec3& b,
                             const Vec3& c);

} // namespace hc
