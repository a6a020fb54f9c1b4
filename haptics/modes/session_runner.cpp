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
  // The batch solve gives the ghost tool per CL point: snap and manual (the operator's first
  // oracle in both hand modes) and the axes of auto.
  if (s.mode == Mode::Snap || s.mode == Mode::Auto || s.mode == Mode::Manual) {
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

  // "Done", one rule for manual and snap: a CL point is done once a record that is free by the
  // exact query has it as its nearest CL point and lies within doneTol of it. The operator's eyes
  // see the same (the recorded trace on the screen) and the statistics count it.
  const double doneTol = s.doneTol_mm > 0 ? s.doneTol_mm : medianStep(flat);
  std::vector<uint8_t> done(n, 0), givenUp(n, 0), returnsTo(n, 0);
  size_t doneCount = 0;
  int32_t open = 0;     // the first CL point neither done nor given up (never decreases)
  int32_t furthest = 0; // the furthest CL point the tool has reached (manual)
  SceneResult exact;
  auto nearestCl = [&](const Vec3& q, int32_t hint, int32_t window) -> int32_t {
    int32_t lo = 0, hi = int32_t(n);
    if (hint >= 0) {
      lo = std::max(0, hint - window);
      hi = std::min(int32_t(n), hint + window + 1);
    }
    int32_t best = -1;
    double bd = kInf;
    for (int32_t k = lo; k < hi; ++k) {
      const double d = (flat.cl[size_t(k)] - q).squaredNorm();
      if (d < bd) {
        bd = d;
        best = k;
      }
    }
    return best;
  };
  auto absorb = [&](const Posture& q) {
    result.postures.push_back(q);
    if (s.onPosture) s.onPosture(q);
    if ((s.mode != Mode::Manual && s.mode != Mode::Snap) || q.clIndex < 0) return;
    const int32_t k = nearestCl(q.position, q.clIndex, 8);
    if (k < 0 || done[size_t(k)] || (flat.cl[size_t(k)] - q.position).norm() > doneTol) return;
    queryScene(s.scene, s.tool, q.position, q.axis.normalized(), yesNo, exact);
    if (exact.collides) return;
    done[size_t(k)] = 1;
    ++doneCount;
  };

  // ---- the operator's eyes
  std::mt19937_64 rng(s.seed * 0x9E3779B97F4A7C15ull + 17);
  double blockedSince = -1, nextLook = 0, answerAt = -1;
  int attempts = 0;
  Vec3 answer = Vec3::UnitZ(), blockAxis = Vec3::UnitZ();
  int32_t lastIndex = -2;
  bool handPaused = false;
  bool suspendedUntilFree = false;
  bool returning = false;
  int32_t returnTo = -1;
  double freeSince = 0;
  const double reaction = hp.reactionDelay_s;
  // The oracle (the ghost tool), the same for both hand modes: on the first two looks the batch
  // solver's axis at the CL point nearest the held pose (snap: the current snap point), then, or
  // where the batch found none, the solver's best free axis at the held pose near the pen's axis
  // (verify: near the asked axis), which the GUI would show as the ghost at that pose.
  auto ask = [&](const ModeStatus& ms, const Vec3& toolPos, const Vec3& axis, int32_t clIndex, Vec3& out) -> bool {
    ++st.oracleCalls;
    if (!verify && attempts < 2 && clIndex >= 0 && ghostValid[size_t(clIndex)]) {
      out = ghost[size_t(clIndex)];
      return true;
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
  auto post = [&](ServoCommand::Kind kind, int32_t code) {
    ServoCommand c;
    c.kind = kind;
    c.code = code;
    servo.post(c);
  };
  double t = 0;
  // Manual: trace the route on from CL point `from` (the target starts after the reaction delay).
  auto traceFrom = [&](int32_t from) {
    std::vector<Vec3> rest{op->intended()};
    rest.insert(rest.end(), flat.cl.begin() + long(std::clamp(from, 0, int32_t(n) - 1)), flat.cl.end());
    op->setPath(std::move(rest), s.traceSpeed_mm_s, t);
  };
  auto giveUp = [&](int32_t k) {
    if (k >= 0 && k < int32_t(n)) givenUp[size_t(k)] = 1;
  };

  const size_t maxTicks = size_t(std::ceil(s.seconds / s.dt_s));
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
    while (servo.popPosture(p)) absorb(p);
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

    int32_t handIndex = -1;
    if (s.mode == Mode::Manual) {
      // Every CL point done or given up: the session is over (the same rule as snap's end).
      while (open < int32_t(n) && (done[size_t(open)] || givenUp[size_t(open)])) ++open;
      if (open >= int32_t(n)) {
        finished = true;
        break;
      }
      handIndex = nearestCl(snap.toolPosition, furthest, int32_t(n));
      // The hand presses the pen into the surface (along the inward normal where it is), so the
      // press does not push it sideways on a slope.
      op->setPressDirection(-flat.normal[size_t(handIndex)]);
      if (!returning) furthest = std::max(furthest, handIndex);
      if (returning) {
        // Paused, the hand carries the pen back along the route; once there it resumes and traces
        // on from the open point.
        if (t >= op->pathEndTime() + reaction) {
          post(ServoCommand::Kind::User, kModeResume);
          returning = false;
          suspendedUntilFree = false;
          traceFrom(returnTo);
          freeSince = -1;
          furthest = returnTo;
        }
        continue;
      }
    }

    if (suspendedUntilFree && !ms.colliding) suspendedUntilFree = false;
    // Manual: blocked while frozen, and while the pen, taken away from a hopeless point, is still
    // red (the hand goes on and keeps turning it).
    const bool blocked =
        s.mode == Mode::Manual ? (ms.frozen || (suspendedUntilFree && ms.colliding)) : (ms.colliding || ms.frozen);
    if (blocked) {
      freeSince = -1;
      if (blockedSince < 0) {
        blockedSince = t;
        attempts = 0;
        nextLook = t + reaction;
        answerAt = -1;
        blockAxis = penAxis;
      }
      if (s.mode == Mode::Manual && s.pauseWhenFrozen && !handPaused && ms.frozen && t - blockedSince >= reaction) {
        op->setPath({op->intended()}, 1.0, t); // stop pushing on
        handPaused = true;
      }
      if (answerAt < 0 && t >= nextLook) {
        Vec3 g;
        const int32_t at = s.mode == Mode::Snap ? ms.index : s.mode == Mode::Manual ? handIndex : -1;
        if (ask(ms, snap.toolPosition, penAxis, at, g)) {
          answer = perturb(g, s.oracleErrorDeg * std::pow(0.5, attempts), rng);
          ++attempts;
          answerAt = t + hp.oracleDelay_s;
        } else {
          // No free axis in sight: try one within the exploration cone around the axis the pen had
          // when it was blocked (a search, not a random walk away from it).
          answer = perturb(blockAxis, std::uniform_real_distribution<double>(0, hp.exploreConeDeg)(rng), rng);
          answerAt = t + reaction;
        }
      }
      if (answerAt >= 0 && t >= answerAt) {
        op->setPreferredAxis(answer);
        nextLook = t + deg2rad(modes::angleDeg(penAxis, answer)) / deg2rad(hp.turnRate_deg_s) + reaction + 0.1;
        answerAt = -1;
      }
      if (t - blockedSince > s.giveUp_s) {
        if (s.mode == Mode::Manual) {
          if (ms.frozen) {
            // Give up the CL point the freeze holds: take the pen away and go on along the route.
            const int32_t k = nearestCl(snap.toolPosition, handIndex, 16);
            giveUp(k);
            post(ServoCommand::Kind::Release, 0);
            suspendedUntilFree = true;
            if (handPaused) {
              traceFrom(k + 1);
              handPaused = false;
            }
          }
        } else {
          post(ServoCommand::Kind::User, kModeSkip);
        }
        blockedSince = -1;
      }
    } else {
      if (freeSince < 0) freeSince = t;
      // Free only for a moment (the pose flickers between free and red): the search and its
      // give-up clock go on; free for a reaction time, they end.
      if (t - freeSince >= reaction) {
        blockedSince = -1;
        answerAt = -1;
      }
      if (s.mode == Mode::Manual && handPaused && t - freeSince >= reaction) {
        // Go on along the route from the point after the last one recorded.
        traceFrom(ms.index + 1);
        handPaused = false;
      }
      // The hand keeps the axis it has (it does not go back to upright).
      if (!verify) op->setPreferredAxis(penAxis);
    }
    // Manual, free for a reaction time (or still red after a give-up with the route run out): the
    // operator sees CL points left behind without a record (the recorded trace shows the gap), or
    // has come to the end of the route with some still open: back to the first open one (seed 000
    // §5.2: "has to move the pen back to a previous position"). A point gone back to three times
    // without success is given up.
    if (s.mode == Mode::Manual && !handPaused && !ms.frozen) {
      const bool atEnd = t > op->pathEndTime() + reaction;
      const bool settled = blocked ? (suspendedUntilFree && atEnd) : t - freeSince >= reaction;
      if (settled && (open + 2 < handIndex || atEnd)) {
        if (returnsTo[size_t(open)] >= 3) {
          giveUp(open);
        } else {
          ++returnsTo[size_t(open)];
          ++st.returns;
          returning = true;
          returnTo = open;
          blockedSince = -1;
          answerAt = -1;
          post(ServoCommand::Kind::User, kModePause);
          std::vector<Vec3> back{op->intended()};
          for (int32_t k = std::min(handIndex, int32_t(n) - 1); k >= open; --k) back.push_back(flat.cl[size_t(k)]);
          op->setPath(std::move(back), s.leadSpeed_mm_s, t);
        }
      }
    }
  }
  servo.stop();
  while (servo.popPosture(p)) absorb(p);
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
    st.clDone = doneCount;
    int32_t reach = finished ? int32_t(n) - 1 : furthest;
    for (const Posture& q : result.postures) reach = std::max(reach, q.clIndex);
    for (int32_t k = 0; k <= reach && k < int32_t(n); ++k) st.clSkipped += done[size_t(k)] ? 0 : 1;
  } else if (s.mode == Mode::Snap) {
    st.clDone = doneCount;
    st.clSkipped = ms.skipped;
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
