#include "haptics/effects.h"
#include <algorithm>
#include <cmath>

namespace hc {

GuidePlane GuidePlane::zConstant(double z0, double r) {
  GuidePlane g;
  g.normal = Vec3::UnitZ();
  g.point = Vec3(0, 0, z0);
  g.radius = r;
  return g;
}

GuidePlane GuidePlane::axisConstant(int axis, double value, double r) {
  GuidePlane g;
  g.normal = Vec3::Zero();
  g.normal[std::clamp(axis, 0, 2)] = 1;
  g.point = Vec3::Zero();
  g.point[std::clamp(axis, 0, 2)] = value;
  g.radius = r;
  return g;
}

bool GuidePlane::fromCommandValues(const double* values, GuidePlane& out) noexcept {
  GuidePlane g;
  g.normal = Vec3(values[0], values[1], values[2]);
  g.point = Vec3(values[3], values[4], values[5]);
  g.radius = values[6];
  if (!(g.normal.allFinite() && g.normal.norm() > 0 && g.point.allFinite() && std::isfinite(g.radius))) return false;
  out = g;
  return true;
}

PlaneConstraint GuidePlane::constraint() const {
  PlaneConstraint c;
  c.active = true;
  c.normal = normal.normalized();
  c.offset = c.normal.dot(point) + radius;
  return c;
}

double GuidePlane::distance(const Vec3& p) const {
  const Vec3 n = normal.normalized();
  return n.dot(p - point) - radius;
}

Vec3 GuidePlane::force(const Vec3& p, const Vec3& v, double k, double b) const {
  const Vec3 n = normal.normalized();
  return (-k * distance(p) - b * n.dot(v)) * n;
}

static Vec3 holdForce(const Vec3& target, const Vec3& p, const Vec3& v, Hold hold, const HoldGains& g,
                      const DeviceSpec& spec, bool& engaged) {
  if (hold == Hold::Release || !engaged) return Vec3::Zero();
  const double k = spec.maxStiffness_N_per_mm * (hold == Hold::Heavy ? g.heavyStiffness : g.lightStiffness);
  const double b = spec.maxDamping_Ns_per_mm * g.damping;
  const Vec3 spring = k * (target - p);
  if (hold == Hold::Light && g.breakAwayForce_N > 0 && spring.norm() > g.breakAwayForce_N) {
    engaged = false; // pulled off: let go
    return Vec3::Zero();
  }
  return spring - b * v;
}

Vec3 SnapPoint::force(const Vec3& p, const Vec3& v, const DeviceSpec& spec) noexcept {
  return holdForce(anchor, p, v, hold, gains, spec, engaged);
}

Vec3 SnapLine::nearest(const Vec3& p) const {
  const Vec3 e = b - a;
  const double l2 = e.squaredNorm();
  const double s = l2 > 0 ? std::clamp((p - a).dot(e) / l2, 0.0, 1.0) : 0.0;
  return a + s * e;
}

Vec3 SnapLine::force(const Vec3& p, const Vec3& v, const DeviceSpec& spec) noexcept {
  return holdForce(nearest(p), p, v, hold, gains, spec, engaged);
}

Vec3 TranslationFreeze::update(bool collides, const Vec3& p, const Vec3& v, const DeviceSpec& spec) noexcept {
  if (collides && !m_frozen) {
    m_frozen = true;
    m_anchor = p;
  } else if (!collides) {
    m_frozen = false;
  }
  if (!m_frozen) return Vec3::Zero();
  bool engaged = true;
  return holdForce(m_anchor, p, v, Hold::Heavy, gains, spec, engaged);
}

} // namespace hc
