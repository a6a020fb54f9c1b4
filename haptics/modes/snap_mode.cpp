#include "haptics/modes/snap_mode.h"
#include <algorithm>

namespace hc {

SnapController::SnapController(const ClPath& path, const SnapParams& params, std::vector<Vec3> ghosts,
                               std::vector<uint8_t> ghostValid)
    : m_params(params), m_ghost(std::move(ghosts)), m_ghostValid(std::move(ghostValid)) {
  for (size_t p = 0; p < path.passes.size(); ++p)
    for (const ClPoint& c : path.passes[p]) {
      m_cl.push_back(c.cl);
      m_pass.push_back(int32_t(p));
    }
  m_ghost.resize(m_cl.size(), Vec3::UnitZ());
  m_ghostValid.resize(m_cl.size(), 0);
  m_done.assign(m_cl.size(), 0);
  m_s.mode = Mode::Snap;
  m_s.total = int32_t(m_cl.size());
  m_s.finished = m_cl.empty();
}

void SnapController::moveTo(int32_t i) noexcept {
  m_index = i;
  m_hold.reset();
  if (i >= int32_t(m_cl.size()) || i < 0) m_s.finished = true;
  else m_s.finished = false;
}

void SnapController::enter(const ServoInput& in) noexcept {
  (void)in;
  moveTo(m_cl.empty() ? 0 : std::max(0, std::min(m_index, int32_t(m_cl.size()) - 1)));
}

void SnapController::command(const ServoCommand& cmd) noexcept {
  if (cmd.kind != ServoCommand::Kind::User) return;
  pointSequenceCommand(cmd, m_index, m_done, m_s, m_recordButton, [this](int32_t i) { moveTo(i); });
}

void SnapController::step(const ServoInput& in, ServoOutput& out) noexcept {
  const Vec3& x = in.device.position;
  const Vec3 axis = in.device.axis();
  out.toolAxis = axis;
  m_s.time_s = in.time_s;
  if (m_s.finished || m_s.paused) {
    out.toolPosition = x;
    m_s.hold = Hold::Release;
    m_s.colliding = m_s.frozen = false;
    m_s.index = m_s.finished ? -1 : m_index;
    publishStatus(m_s);
    return;
  }
  const size_t i = size_t(m_index);
  const Vec3& anchor = m_cl[i];
  const PointHoldParams hp{m_params.gains, m_params.freshTolDeg, m_params.stillTime_s, m_params.stillDeg,
                           m_params.arriveTol_mm};
  const PointHoldTick h = m_hold.step(in, anchor, hp, out, m_s);
  const bool button = m_recordButton;
  m_recordButton = false;
  if (h.freeHere && h.nearAnchor && (h.still || button)) {
    out.record = true;
    // The axis the exact query found free (the collision state's, within freshTolDeg of the pen's).
    fillRecord(out.posture, anchor, in.collision.axis, in.time_s, Mode::Snap,
               m_hold.flags() | (button && !h.still ? kFlagButton : 0u), m_index);
    if (m_done[i] != 1) {
      if (m_done[i] == 2 && m_s.skipped > 0) m_s.skipped--;
      m_done[i] = 1;
    }
    m_s.recorded++;
    moveTo(m_index + 1);
  }

  m_s.index = m_s.finished ? -1 : m_index;
  m_s.next = m_index + 1 < int32_t(m_cl.size()) ? m_index + 1 : -1;
  m_s.target = m_s.finished ? anchor : m_cl[size_t(m_index)];
  const size_t gi = m_s.finished ? i : size_t(m_index);
  m_s.ghostValid = m_ghostValid[gi] != 0;
  m_s.ghostPosition = m_cl[gi];
  m_s.ghostAxis = m_ghost[gi];
  publishStatus(m_s);
}

} // namespace hc
