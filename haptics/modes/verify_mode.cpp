#include "haptics/modes/verify_mode.h"
#include <algorithm>

namespace hc {

VerifyController::VerifyController(const ToolPath& test, std::vector<uint8_t> testCollides, const VerifyParams& params)
    : m_params(params), m_test(test.postures), m_collides(std::move(testCollides)) {
  m_collides.resize(m_test.size(), 0);
  m_done.assign(m_test.size(), 0);
  m_s.mode = Mode::Verify;
  m_s.total = int32_t(m_test.size());
  m_s.finished = m_test.empty();
}

Vec3 VerifyController::firstGuess(size_t i) const {
  const Vec3 a = m_test[i].axis.normalized();
  if (!m_collides[i] || !m_haveCarry) return a;
  return (m_carry * a).normalized();
}

void VerifyController::moveTo(int32_t i) noexcept {
  m_index = i;
  m_hold.reset();
  m_s.finished = i < 0 || i >= int32_t(m_test.size());
  if (!m_s.finished) m_guess = firstGuess(size_t(i));
}

void VerifyController::enter(const ServoInput& in) noexcept {
  (void)in;
  moveTo(m_test.empty() ? 0 : std::clamp(m_index, 0, int32_t(m_test.size()) - 1));
}

void VerifyController::command(const ServoCommand& cmd) noexcept {
  if (cmd.kind != ServoCommand::Kind::User) return;
  if (pointSequenceCommand(cmd, m_index, m_done, m_s, m_recordButton, [this](int32_t i) { moveTo(i); })) return;
  if (cmd.code == kModeSetGhost) {
    m_s.ghostValid = cmd.values[6] != 0;
    m_s.ghostPosition = Vec3(cmd.values[0], cmd.values[1], cmd.values[2]);
    m_s.ghostAxis = Vec3(cmd.values[3], cmd.values[4], cmd.values[5]);
  }
}

void VerifyController::step(const ServoInput& in, ServoOutput& out) noexcept {
  const Vec3& x = in.device.position;
  const Vec3 axis = in.device.axis();
  out.toolAxis = axis;
  m_s.time_s = in.time_s;
  if (m_s.finished || m_s.paused) {
    out.toolPosition = x;
    m_s.hold = Hold::Release;
    m_s.colliding = m_s.frozen = false;
    m_s.index = m_s.finished ? -1 : m_index;
    m_s.targetAxisValid = false;
    publishStatus(m_s);
    return;
  }
  const size_t i = size_t(m_index);
  const Posture& t = m_test[i];
  const Vec3& anchor = t.position;
  const PointHoldParams hp{m_params.gains, m_params.freshTolDeg, m_params.stillTime_s, m_params.stillDeg,
                           m_params.arriveTol_mm};
  const PointHoldTick h = m_hold.step(in, anchor, hp, out, m_s);
  const bool button = m_recordButton;
  m_recordButton = false;
  const bool matches = modes::angleDeg(axis, m_guess) <= m_params.matchDeg;
  const bool correcting = m_collides[i] || m_hold.collidedSeen();
  if (h.freeHere && h.nearAnchor && ((matches && !correcting) || (correcting && h.still) || button)) {
    // A free test posture the hand matched keeps its own axis (free by the exact query before the
    // run); otherwise the axis the exact query found free at this tick.
    const Vec3 a = (!correcting && matches && !button) ? t.axis.normalized() : in.collision.axis.normalized();
    const bool corrected = m_collides[i] || modes::angleDeg(a, t.axis) > m_params.matchDeg;
    uint32_t flags = m_hold.flags() | (corrected ? kFlagCorrected : 0u) | (button ? kFlagButton : 0u);
    if (m_havePrev) {
      // The rate check: only over moves of at least minRateStep_mm; a turn in place (a shorter
      // move) has no rate and is counted apart, in degrees.
      const double d = (anchor - m_prevPos).norm();
      const double turn = modes::angleDeg(a, m_prevAxis);
      if (d >= m_params.minRateStep_mm) {
        const double rate = turn / d;
        m_s.maxRateDegPerMm = std::max(m_s.maxRateDegPerMm, rate);
        if (rate > m_params.maxChangeDegPerMm) {
          flags |= kFlagAxisJump;
          m_s.axisJumps++;
        }
      } else if (turn > 0) {
        m_s.turnsInPlace++;
        m_s.turnInPlaceMaxDeg = std::max(m_s.turnInPlaceMaxDeg, turn);
      }
    }
    out.record = true;
    fillRecord(out.posture, anchor, a, in.time_s, Mode::Verify, flags, m_index);
    if (corrected) {
      m_s.corrected++;
      m_carry = Eigen::Quaterniond::FromTwoVectors(t.axis.normalized(), a);
      m_haveCarry = true;
    }
    if (m_done[i] == 2 && m_s.skipped > 0) m_s.skipped--;
    m_done[i] = 1;
    m_havePrev = true;
    m_prevPos = anchor;
    m_prevAxis = a;
    m_s.recorded++;
    moveTo(m_index + 1);
  }

  m_s.index = m_s.finished ? -1 : m_index;
  m_s.next = m_index + 1 < int32_t(m_test.size()) ? m_index + 1 : -1;
  m_s.target = m_s.finished ? anchor : m_test[size_t(m_index)].position;
  m_s.targetAxis = m_guess;
  m_s.targetAxisValid = !m_s.finished;
  publishStatus(m_s);
}

} // namespace hc
