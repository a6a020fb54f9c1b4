#include "haptics/modes/session_runner.h"
#include "haptics/modes/auto_mode.h"
#include "haptics/servo_loop.h"
#include "haptics/sim_pen_device.h"
#include "model/core/error.h"
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <random>

namespace hc {

namespace {

struct Flat {
  std::vector<Vec3> cl;
  std::vector<Vec3> normal;
  std::vector<int32_t> pass;
};

Flat flatten(const ClPath& path) {
  Flat f;
  for (size_t p = 0; p < path.passes.size(); ++p)
    for (const ClPoint& c : path.passes[p]) {
      f.cl.push_back(c.cl);
      f.normal.push_back(c.normal);
      f.pass.push_back(int32_t(p));
    }
  return f;
}

Flat flatten(const ToolPath& tp) {
  Flat f;
  size_t ps = 0;
  int32_t pass = -1;
  for (size_t i = 0; i < tp.postures.size(); ++i) {
    while (ps < tp.passStarts.size() && tp.passStarts[ps] <= i) {
      ++ps;
      ++pass;
    }
    f.cl.push_back(tp.postures[i].position);
    f.normal.push_back(tp.postures[i].axis);
    f.pass.push_back(std::max(pass, int32_t(0)));
  }
  return f;
}

void checkFinite(const Vec3& v, const char* what) {
  if (!v.allFinite()) throw InputError("session", std::string("non-finite value in the ") + what);
}

// Rotates a about a random perpendicular by deg.
Vec3 perturb(const Vec3& a, double deg, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  Vec3 k = a.unitOrthogonal();
  k = Eigen::AngleAxisd(2 * kPi * u(rng), a) * k;
  return (Eigen::AngleAxisd(deg2rad(deg), k) * a).normalized();
}

double medianStep(const Flat& f) {
  std::vector<double> d;
  for (size_t i = 1; i < f.cl.size(); ++i)
    if (f.pass[i] == f.pass[i - 1]) d.push_back((f.cl[i] - f.cl[i - 1]).norm());
  if (d.empty()) return 1.0;
  std::nth_element(d.begin(), d.begin() + long(d.size() / 2), d.end());
  return d[d.size() / 2];
}

} // namespace

std::vector<Posture> latestPerIndex(const std::vector<Posture>& postures) {
  std::vector<Posture> out;
  std::vector<const Posture*> byIndex;
  for (const Posture& p : postures) {
    if (p.clIndex < 0) {
      out.push_back(p);
      continue;
    }
    if (size_t(p.clIndex) >= byIndex.size()) byIndex.resize(size_t(p.clIndex) + 1, nullptr);
    byIndex[size_t(p.clIndex)] = &p;
  }
  for (const Posture* p : byIndex)
    if (p) out.push_back(*p);
  return out;
}

SessionResult runSession(const SessionSetup& s) {
  const auto wall0 = std::chrono::steady_clock::now();
  if (!s.scene.part) throw InputError("session", "no part model");
  if (s.scene.part->mesh().empty()) throw InputError("session", "the part has no triangles");
  s.tool.validate();
  if (!(s.dt_s > 0) || s.dt_s > 0.01) throw InputError("session", "dt must be in (0, 0.01] s");
  if (!(s.seconds > 0) || !std::isfinite(s.seconds)) throw InputError("session", "seconds must be > 0");
  if (s.workerEvery < 1) throw InputError("session", "workerEvery must be >= 1");
  const bool verify = s.mode == Mode::Verify;
  if (s.mode == Mode::None) throw InputError("session", "no mode");
  if (verify && s.testPath.postures.empty()) throw InputError("session", "verify needs a test path with postures");
  if (!verify && s.path.pointCount() == 0) throw InputError("session", "the CL path has no points");
  for (const auto& pass : s.path.passes)
    for (const ClPoint& c : pass) checkFinite(c.cl, "CL path");
  for (const Posture& p : s.testPath.postures) {
    checkFinite(p.position, "test path");
    checkFinite(p.axis, "test path");
    if (p.axis.norm() < 1e-9) throw InputError("session", "zero axis in the test path");
  }

  const Flat flat = verify ? flatten(s.testPath) : flatten(s.path);
  const size_t n = flat.cl.size();
  const double r = s.tool.radius();
  OrientParams orient = s.orient;
  orient.progress = nullptr;
  orient.cancelled = nullptr;

  SessionResult result;
  SessionStats& st = result.stats;
  st.mode = modes::modeLabel(s.mode);
  st.clTotal = n;

  // ---- before the run (off the servo thread): ghosts, the test path's collisions, auto axes
  std::vector<Vec3> ghost(n, Vec3::UnitZ());
  std::vector<uint8_t> ghostValid(n, 0);
  std::vector<uint8_t> testCollides(n, 0);
  OrientResult solved;
  if (s.mode == Mode::Snap || s.mode == Mode::Auto) {
    solved = solveOrientations(s.scene, s.tool, s.path, orient);
    size_t k = 0;
    for (const auto& pass : solved.passes)
      for (const OrientedPoint& o : pass) {
        ghost[k] = o.axis;
        ghostValid[k] = o.solved;
        ++k;
      }
  }
  if (verify) {
    SceneResult sr;
    for (size_t i = 0; i < n; ++i) {
      queryScene(s.scene, s.tool, flat.cl[i], s.testPath.postures[i].axis.normalized(), ExactRequest{}, sr);
      testCollides[i] = sr.collides;
      st.testColliding += sr.collides;
    }
  }

  // ---- the controller
  std::unique_ptr<ModeController> ctrl;
  switch (s.mode) {
  case Mode::Manual: ctrl = std::make_unique<ManualController>(r, s.manual, flat.cl); break;
  case Mode::Snap: ctrl = std::make_unique<SnapController>(s.path, s.snap, ghost, ghostValid); break;
  case Mode::Verify: ctrl = std::make_unique<VerifyController>(s.testPath, testCollides, s.verify); break;
  case Mode::Auto: ctrl = std::make_unique<AutoController>(s.path, solved); break;
  default: throw InputError("session", "unknown mode");
  }

  // ---- device, operator, servo, scene
  DeviceSpec spec = touchClassSpec();
  {
    Box3 b = s.scene.part->bounds();
    for (const Vec3& p : flat.cl) b.extend(p);
    spec.workspaceCentre = b.center();
    spec.workspace_mm = spec.workspace_mm.cwiseMax(b.size() + Vec3::Constant(20));
  }
  auto pen = std::make_shared<SimPenDevice>(spec);
  OperatorParams hp = s.hand;
  hp.seed = s.seed;
  hp.freezeLag_mm = 1e9; // the eyes below decide when to turn the pen
  if (s.mode != Mode::Manual) hp.pressForce_N = 0;
  auto op = std::make_shared<SimOperator>(hp);
  pen->setOperator(op);
  pen->setClock(SimPenDevice::Clock::Stepped, s.dt_s);
  pen->open();
  const Vec3 startAxis = verify ? s.testPath.postures[0].axis.normalized() : Vec3::UnitZ();
  op->setPreferredAxis(startAxis);
  Vec3 start = flat.cl[0];
  if (s.mode == Mode::Manual) start += 0.5 * flat.normal[0].normalized();
  pen->placeAt(start, startAxis);

  ServoConfig cfg;
  cfg.rate_hz = 1.0 / s.dt_s;
  cfg.realtimePriority = false;
  cfg.rampIn_s = 0.05;
  ServoLoop servo(pen, cfg);
  LocalSetExchange sets;
  TripleBuffer<CollisionState> collision;
  servo.setLocalSets(&sets);
  servo.setCollisionSource(&collision);
  servo.setController(ctrl.get());
  std::vector<uint32_t> scratch;
  scratch.reserve(1 << 14);
  uint64_t generation = 0;
  SceneResult sr;
  ExactRequest yesNo;
  yesNo.wantDistance = false;
  auto refresh = [&](const Vec3& c, const Vec3& axis) {
    LocalTriangleSet& set = sets.back();
    gatherLocalSet(*s.scene.part, c, r + s.gatherMargin_mm, set, scratch);
    set.generation = ++generation;
    sets.publish();
    queryScene(s.scene, s.tool, c, axis, yesNo, sr);
    CollisionState& cs = collision.back();
    cs.valid = true;
    cs.collides = sr.collides;
    cs.clearance = sr.clearance;
    cs.position = c;
    cs.axis = axis;
    cs.generation = generation;
    collision.publish();
  };
  refresh(start, startAxis);

  // Manual: the hand traces the route (CL points in order).
  if (s.mode == Mode::Manual) op->setPath(flat.cl, s.traceSpeed_mm_s, 0.0);

  // ---- the operator's eyes
  std::mt19937_64 rng(s.seed * 0x9E3779B97F4A7C15ull + 17);
  double blockedSince = -1, nextLook = 0, answerAt = -1;
  int attempts = 0;
  Vec3 answer = Vec3::UnitZ();
  int32_t lastIndex = -2;
  bool handPaused = false;
  bool suspendedUntilFree = false;
  double freeSince = 0;
  const double reaction = hp.reactionDelay_s;
  auto ask = [&](const ModeStatus& ms, const Vec3& toolPos, const Vec3& axis, Vec3& out) -> bool {
    ++st.oracleCalls;
    if (s.mode == Mode::Snap) {
      out = ms.ghostAxis;
      return ms.ghostValid;
    }
    const Vec3 near = verify && ms.targetAxisValid ? ms.targetAxis : axis;
    const AxisQuery q = bestFreeAxis(s.scene, s.tool, toolPos, near, orient);
    ServoCommand c;
    c.kind = ServoCommand::Kind::User;
    c.code = kModeSetGhost;
    for (int k = 0; k < 3; ++k) {
      c.values[k] = toolPos[k];
      c.values[3 + k] = q.axis[k];
    }
    c.values[6] = q.found ? 1 : 0;
    servo.post(c);
    out = q.axis;
    return q.found;
  };

  const size_t maxTicks = size_t(std::ceil(s.seconds / s.dt_s));
  double t = 0;
  Posture p;
  bool finished = false;
  size_t tick = 0;
  for (; tick < maxTicks; ++tick) {
    if (tick % size_t(s.workerEvery) == 0 && tick > 0) {
      const WorkerPose& wp = servo.workerPose().read();
      if (wp.valid) refresh(wp.position, wp.axis);
    }
    servo.stepOnce(s.dt_s);
    t = double(tick + 1) * s.dt_s;
    while (servo.popPosture(p)) {
      result.postures.push_back(p);
      if (s.onPosture) s.onPosture(p);
    }
    const ModeStatus& ms = ctrl->status();
    if (ms.finished) {
      finished = true;
      break;
    }
    if (s.cancelled && (tick & 255) == 0 && s.cancelled()) break;
    const ServoSnapshot& snap = servo.snapshot();
    const Vec3 penAxis = snap.device.axis();

    // Follow the lead to a new point (snap, verify): anticipated, so no reaction delay.
    if (s.mode == Mode::Snap || s.mode == Mode::Verify) {
      if (ms.index != lastIndex && ms.index >= 0) {
        lastIndex = ms.index;
        op->setPath({op->intended(), ms.target}, s.leadSpeed_mm_s, t - reaction);
        if (verify && ms.targetAxisValid) op->setPreferredAxis(ms.targetAxis);
        blockedSince = -1;
        answerAt = -1;
      }
    }

    if (suspendedUntilFree && !ms.colliding) suspendedUntilFree = false;
    const bool blocked = s.mode == Mode::Manual ? (ms.frozen && !suspendedUntilFree) : (ms.colliding || ms.frozen);
    if (blocked) {
      freeSince = -1;
      if (blockedSince < 0) {
        blockedSince = t;
        attempts = 0;
        nextLook = t + reaction;
        answerAt = -1;
      }
      if (s.mode == Mode::Manual && s.pauseWhenFrozen && !handPaused && t - blockedSince >= reaction) {
        op->setPath({op->intended()}, 1.0, t); // stop pushing on
        handPaused = true;
      }
      if (answerAt < 0 && t >= nextLook) {
        Vec3 g;
        if (ask(ms, snap.toolPosition, penAxis, g)) {
          answer = perturb(g, s.oracleErrorDeg * std::pow(0.5, attempts), rng);
          ++attempts;
          answerAt = t + hp.oracleDelay_s;
        } else {
          // No free axis in sight: look around the current axis.
          answer = perturb(penAxis, std::uniform_real_distribution<double>(0, hp.exploreConeDeg)(rng), rng);
          answerAt = t + reaction;
        }
      }
      if (answerAt >= 0 && t >= answerAt) {
        op->setPreferredAxis(answer);
        nextLook = t + deg2rad(modes::angleDeg(penAxis, answer)) / deg2rad(hp.turnRate_deg_s) + reaction + 0.1;
        answerAt = -1;
      }
      if (t - blockedSince > s.giveUp_s) {
        // Snap/verify: skip the point. Manual: take the pen away and go on along the route.
        ServoCommand c;
        if (s.mode == Mode::Manual) {
          c.kind = ServoCommand::Kind::Release;
          if (handPaused) {
            const size_t from = size_t(std::clamp(ms.index + 1, 0, int32_t(n) - 1));
            std::vector<Vec3> rest{op->intended()};
            rest.insert(rest.end(), flat.cl.begin() + long(from), flat.cl.end());
            op->setPath(std::move(rest), s.traceSpeed_mm_s, t);
            handPaused = false;
          }
          suspendedUntilFree = true;
        } else {
          c.kind = ServoCommand::Kind::User;
          c.code = kModeSkip;
        }
        servo.post(c);
        blockedSince = -1;
      }
    } else {
      blockedSince = -1;
      answerAt = -1;
      if (freeSince < 0) freeSince = t;
      if (s.mode == Mode::Manual && handPaused && t - freeSince >= reaction) {
        // Go on along the route from the point after the last one recorded.
        const size_t from = size_t(std::clamp(ms.index + 1, 0, int32_t(n) - 1));
        std::vector<Vec3> rest{op->intended()};
        rest.insert(rest.end(), flat.cl.begin() + long(from), flat.cl.end());
        op->setPath(std::move(rest), s.traceSpeed_mm_s, t);
        handPaused = false;
      }
      // The hand keeps the axis it has (it does not go back to upright).
      if (!verify) op->setPreferredAxis(penAxis);
    }
    if (s.mode == Mode::Manual && !handPaused && t > op->pathEndTime() + reaction + 0.5) {
      finished = true;
      break;
    }
  }
  servo.stop();
  while (servo.popPosture(p)) {
    result.postures.push_back(p);
    if (s.onPosture) s.onPosture(p);
  }
  st.ticks = tick;
  st.finished = finished;
  st.duration_s = t;

  // ---- statistics
  const ModeStatus& ms = ctrl->status();
  st.postures = result.postures.size();
  st.collisionsMet = ms.collisionsMet;
  st.frozen_s = ms.frozen_s;
  st.corrected = ms.corrected;
  st.axisJumps = ms.axisJumps;
  st.maxAxisRateDegPerMm = ms.maxRateDegPerMm;
  st.turnsInPlace = ms.turnsInPlace;
  st.turnInPlaceMaxDeg = ms.turnInPlaceMaxDeg;
  const std::vector<Posture> latest = latestPerIndex(result.postures);
  if (s.mode == Mode::Manual) {
    const double tol = s.doneTol_mm > 0 ? s.doneTol_mm : medianStep(flat);
    std::vector<uint8_t> done(n, 0);
    int32_t maxIndex = -1;
    for (const Posture& q : result.postures) {
      maxIndex = std::max(maxIndex, q.clIndex);
      const int32_t c = q.clIndex;
      for (int32_t k = std::max(0, c - 8); k < std::min(int32_t(n), c + 9); ++k)
        if ((flat.cl[size_t(k)] - q.position).norm() <= tol) done[size_t(k)] = 1;
    }
    for (int32_t k = 0; k <= maxIndex; ++k) (done[size_t(k)] ? st.clDone : st.clSkipped)++;
  } else {
    st.clDone = latest.size();
    st.clSkipped = ms.skipped;
  }
  st.sPerCl = st.clDone > 0 ? st.duration_s / double(st.clDone) : 0.0;
  double sum2 = 0;
  for (size_t k = 0; k < result.postures.size(); ++k) {
    const Posture& q = result.postures[k];
    const ClosestPoint cp = s.scene.part->closestPoint(q.position, r + 10);
    const double dev = std::abs((std::isfinite(cp.distance) ? cp.distance : r + 10) - r);
    sum2 += dev * dev;
    st.clMax_mm = std::max(st.clMax_mm, dev);
    if (k > 0) {
      const Posture& a = result.postures[k - 1];
      const bool samePass = a.clIndex >= 0 && q.clIndex >= 0 && flat.pass[size_t(a.clIndex)] == flat.pass[size_t(q.clIndex)];
      if (samePass) {
        // The path's own step between adjacent CL points is not a pen jump.
        const int32_t gap = std::abs(q.clIndex - a.clIndex);
        double excess = (q.position - a.position).norm();
        if (gap == 1) excess -= (flat.cl[size_t(q.clIndex)] - flat.cl[size_t(a.clIndex)]).norm();
        if (excess > s.jumpThreshold_mm) st.jumpsOver1mm++;
      }
    }
  }
  st.clRms_mm = result.postures.empty() ? 0.0 : std::sqrt(sum2 / double(result.postures.size()));
  SceneResult check;
  for (const Posture& q : latest) {
    queryScene(s.scene, s.tool, q.position, q.axis, ExactRequest{}, check);
    st.resultColliding += check.collides;
    if (verify && q.clIndex >= 0 && testCollides[size_t(q.clIndex)] && (q.flags & kFlagCorrected)) st.caught++;
  }
  st.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wall0).count();
  return result;
}

} // namespace hc
