#include "haptics/proxy_controller.h"

namespace hc {

ProxyController::ProxyController(double radius, const RenderGains& gains) : m_gains(gains) {
  ProxyParams p;
  p.radius = radius;
  m_proxy = GodObjectProxy(p);
}

void ProxyController::enter(const ServoInput& in) noexcept {
  (void)in;
  m_proxy.release();
}

void ProxyController::command(const ServoCommand& cmd) noexcept {
  switch (cmd.kind) {
  case ServoCommand::Kind::SetGuidePlane: {
    GuidePlane g;
    if (GuidePlane::fromCommandValues(cmd.values, g)) m_plane = g.constraint();
    break;
  }
  case ServoCommand::Kind::ClearGuidePlane: m_plane.active = false; break;
  case ServoCommand::Kind::Release: m_proxy.release(); break;
  default: break;
  }
}

void ProxyController::step(const ServoInput& in, ServoOutput& out) noexcept {
  const Vec3& x = in.device.position;
  m_proxy.update(x, *in.local, m_plane);
  out.toolAxis = in.device.axis();
  if (!m_proxy.engaged()) {
    out.toolPosition = x;
    return;
  }
  const double k = in.spec->maxStiffness_N_per_mm * m_gains.stiffness;
  const double b = in.spec->maxDamping_Ns_per_mm * m_gains.damping;
  const Vec3 spring = k * (m_proxy.position() - x);
  const bool touching = m_proxy.contact() || m_plane.active;
  out.force_N = spring - (touching && spring.norm() > 1e-6 ? b : 0.0) * in.device.velocity;
  out.proxyValid = true;
  out.proxy = m_proxy.position();
  out.toolPosition = m_proxy.position();
  out.contact = m_proxy.contact();
}

PointCloudController::PointCloudController(double radius, const RenderGains& gains)
    : m_radius(radius), m_gains(gains) {}

void PointCloudController::step(const ServoInput& in, ServoOutput& out) noexcept {
  const Vec3& x = in.device.position;
  out.toolPosition = x;
  out.toolAxis = in.device.axis();
  m_last = Vec3::Constant(kInf);
  const LocalTriangleSet& set = *in.local;
  if (!set.valid) return;
  const double r2 = m_radius * m_radius;
  // The first point found inside the ball, in the order the tree handed the triangles over.
  for (uint32_t i = 0; i < set.count; ++i) {
    const LocalTriangle& t = set.tris[i];
    if ((t.centre - x).norm() - t.bound > m_radius) continue;
    for (const Vec3* q : {&t.a, &t.b, &t.c}) {
      const Vec3 d = x - *q;
      const double d2 = d.squaredNorm();
      if (d2 < r2 && d2 > 0) {
        const double dist = std::sqrt(d2);
        const double k = in.spec->maxStiffness_N_per_mm * m_gains.stiffness;
        const double b = in.spec->maxDamping_Ns_per_mm * m_gains.damping;
        out.force_N = k * (m_radius - dist) * (d / dist) - b * in.device.velocity;
        out.contact = true;
        m_last = *q;
        return;
      }
    }
  }
}

} // namespace hc
