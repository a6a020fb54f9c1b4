#include "haptics/modes/manual_mode.h"
#include <algorithm>

namespace hc {

ManualController::ManualController(double radius, const ManualParams& params, std::vector<Vec3> clPoints)
    : m_params(params), m_cl(std::move(clPoints)) {
  ProxyParams p;
  p.radius = radius;
  m_proxy = GodObjectProxy(p);
  m_s.mode = Mode::Manual;
  m_s.total = int32_t(m_cl.size());
}

void ManualController::enter(const ServoInput& in) noexcept {
  (void)in;
  m_proxy.release();
  m_frozen = false;
}

void ManualController::command(const ServoCommand& cmd) noexcept {
  switch (cmd.kind) {
  case ServoCommand::Kind::SetGuidePlane: {
    GuidePlane g;
    if (GuidePlane::fromCommandValues(cmd.values, g)) m_plane = g.constraint();
    break;
  }
  case ServoCommand::Kind::ClearGuidePlane: m_plane.active = false; break;
  case ServoCommand::Kind::Release:
    // The hand takes the pen off (no axis frees it here): the freeze lets go until free again.
    if (m_frozen) m_suspended = true;
    m_frozen = false;
    break;
  case ServoCommand::Kind::User:
    if (cmd.code == kModeRecord) m_recordButton = true;
    else if (cmd.code == kModePause) m_s.paused = true;
    else if (cmd.code == kModeResume) {
      m_s.paused = false;
      m_suspended = false; // a fresh start where the hand has put the pen: the freeze may hold again
    }
    else if (cmd.code == kModeSetGhost) {
      m_s.ghostValid = cmd.values[6] != 0;
      m_s.ghostPosition = Vec3(cmd.values[0], cmd.values[1], cmd.values[2]);
      m_s.ghostAxis = Vec3(cmd.values[3], cmd.values[4], cmd.values[5]);
    }
    break;
  default: break;
  }
}

int32_t ManualController::nearestIndex(const Vec3& p) noexcept {
  if (m_cl.empty()) return -1;
  const int32_t n = int32_t(m_cl.size());
  int32_t lo = 0, hi = n;
  if (m_lastIndex >= 0) {
    lo = std::max(0, m_lastIndex - m_params.indexWindow);
    hi = std::min(n, m_lastIndex + m_params.indexWindow + 1);
  }
  int32_t best = lo;
  double bd = kInf;
  for (int32_t i = lo; i < hi; ++i) {
    const double d = (m_cl[size_t(i)] - p).squaredNorm();
    if (d < bd) { bd = d; best = i; }
  }
  if (bd > 4.0 && (lo > 0 || hi < n)) {
    // Far from everything in the window (the hand went back or jumped): search the whole path.
    for (int32_t i = 0; i < n; ++i) {
      const double d = (m_cl[size_t(i)] - p).squaredNorm();
      if (d < bd) { bd = d; best = i; }
    }
  }
  m_lastIndex = best;
  return best;
}

void ManualController::step(const ServoInput& in, ServoOutput& out) noexcept {
  const Vec3& x = in.device.position;
  const Vec3 axis = in.device.axis();
  const DeviceSpec& spec = *in.spec;
  const bool colliding = in.collision.valid && in.collision.collides;
  if (colliding && !m_wasColliding) m_s.collisionsMet++;
  m_wasColliding = colliding;
  out.toolAxis = axis;

  // The freeze: begins where the collision is first seen (not while paused: the hand is moving
  // the pen elsewhere), ends when the state says free.
  const bool wasFrozen = m_frozen;
  if (!colliding) m_suspended = false;
  if (colliding && !m_frozen && !m_suspended && !m_s.paused) {
    m_frozen = true;
    m_anchorContact = m_proxy.engaged() && m_proxy.contact();
    m_anchor = m_proxy.engaged() ? m_proxy.position() : x;
  } else if (!colliding) {
    m_frozen = false;
  }
  if (colliding) m_pendingFlags |= kFlagCollided;

  if (m_frozen) {
    const double k = spec.maxStiffness_N_per_mm * m_params.freezeGains.heavyStiffness;
    const double b = spec.maxDamping_Ns_per_mm * m_params.freezeGains.damping;
    out.force_N = k * (m_anchor - x) - b * in.device.velocity;
    out.toolPosition = m_anchor;
    out.proxyValid = m_proxy.engaged();
    out.proxy = m_anchor;
    out.frozen = true;
    m_pendingFlags |= kFlagFrozen;
    m_s.frozen_s += in.dt_s;
  } else {
    m_proxy.update(x, *in.local, m_plane);
    if (m_proxy.engaged()) {
      const double k = spec.maxStiffness_N_per_mm * m_params.gains.stiffness;
      const double b = spec.maxDamping_Ns_per_mm * m_params.gains.damping;
      const Vec3 spring = k * (m_proxy.position() - x);
      const bool touching = m_proxy.contact() || m_plane.active;
      out.force_N = spring - (touching && spring.norm() > 1e-6 ? b : 0.0) * in.device.velocity;
      out.proxyValid = true;
      out.proxy = m_proxy.position();
      out.toolPosition = m_proxy.position();
      out.contact = m_proxy.contact();
    } else {
      out.toolPosition = x;
    }
  }

  // Recording. The tick the freeze lets go, the pose it held (in contact, now free at this axis:
  // the pen was turned clear) is recorded before the tool follows the hand.
  const bool button = m_recordButton;
  m_recordButton = false;
  const bool releasedHere = wasFrozen && !m_frozen && m_anchorContact && !m_s.paused &&
                            modes::stateAt(in.collision, m_anchor, axis, m_params.freshTol_mm, m_params.freshTolDeg) &&
                            !in.collision.collides;
  if (releasedHere) {
    out.record = true;
    fillRecord(out.posture, m_anchor, axis, in.time_s, Mode::Manual, kFlagContact | m_pendingFlags, 0);
    out.posture.clIndex = nearestIndex(m_anchor);
    m_pendingFlags = 0;
    m_haveRecord = true;
    m_lastPos = m_anchor;
    m_lastAxis = out.posture.axis;
    m_s.recorded++;
    m_s.index = out.posture.clIndex;
  } else if (!m_s.paused && !m_frozen && out.contact &&
      modes::stateAt(in.collision, out.toolPosition, axis, m_params.freshTol_mm, m_params.freshTolDeg) &&
      !in.collision.collides) {
    const bool moved = !m_haveRecord || (out.toolPosition - m_lastPos).norm() > m_params.recordDistance_mm ||
                       modes::angleDeg(axis, m_lastAxis) > m_params.recordAngleDeg;
    if (moved || button) {
      out.record = true;
      Posture& p = out.posture;
      p.position = out.toolPosition;
      p.axis = axis.normalized();
      p.time_s = in.time_s;
      p.mode = Mode::Manual;
      p.flags = kFlagContact | m_pendingFlags | (button && !moved ? kFlagButton : 0u);
      p.clIndex = nearestIndex(p.position);
      m_pendingFlags = 0;
      m_haveRecord = true;
      m_lastPos = p.position;
      m_lastAxis = p.axis;
      m_s.recorded++;
      m_s.index = p.clIndex;
    }
  }

  m_s.colliding = colliding;
  m_s.frozen = m_frozen;
  m_s.hold = m_frozen ? Hold::Heavy : Hold::Release;
  m_s.target = out.toolPosition;
  m_s.time_s = in.time_s;
  publishStatus(m_s);
}

} // namespace hc
