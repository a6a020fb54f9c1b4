#include "views/session_link.h"
#include "haptics/scene_worker.h"
#include "haptics/sim_operator.h"
#include "haptics/sim_pen_device.h"
#include "haptics/stylus_device.h"
#include "model/core/error.h"
#include "views/project_link.h"
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <thread>

namespace hc::views {

namespace {

struct Flat {
  std::vector<Vec3> cl, normal;
};

Flat flatten(const ClPath& path) {
  Flat f;
  for (const auto& pass : path.passes)
    for (const ClPoint& c : pass) {
      f.cl.push_back(c.cl);
      f.normal.push_back(c.normal.norm() > 0 ? Vec3(c.normal.normalized()) : Vec3::UnitZ());
    }
  return f;
}

Flat flatten(const ToolPath& tp) {
  Flat f;
  for (const Posture& p : tp.postures) {
    f.cl.push_back(p.position);
    f.normal.push_back(p.axis.normalized());
  }
  return f;
}

// Rotates a about a random perpendicular by deg.
Vec3 perturb(const Vec3& a, double deg, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  Vec3 k = a.unitOrthogonal();
  k = Eigen::AngleAxisd(2 * kPi * u(rng), a) * k;
  return (Eigen::AngleAxisd(deg2rad(deg), k) * a).normalized();
}

ServoCommand userCommand(int32_t code) {
  ServoCommand c;
  c.kind = ServoCommand::Kind::User;
  c.code = code;
  return c;
}

// What the servo loop sees of the simulated pen: the newest state the hand thread published,
// and the force it writes, handed back the same way. Copies only (servo-thread safe).
class LinkedPen : public HapticDevice {
public:
  explicit LinkedPen(const DeviceSpec& spec) { m_spec = spec; }
  std::string name() const override { return "sim-pen (simulated operator)"; }
  bool open() override { return true; }
  DeviceStatus status() const noexcept override { return DeviceStatus::Ok; }
  void read(DeviceState& out) noexcept override { out = m_state.read(); }
  void writeForce(const Vec3& force_N, const Vec3& torque_Nmm) noexcept override {
    Force& f = m_force.back();
    f.force = force_N.allFinite() ? force_N : Vec3::Zero();
    f.torque = torque_Nmm.allFinite() ? torque_Nmm : Vec3::Zero();
    m_force.publish();
  }
  struct Force {
    Vec3 force = Vec3::Zero(), torque = Vec3::Zero();
  };
  TripleBuffer<DeviceState> m_state; // writer: hand thread, reader: servo thread
  TripleBuffer<Force> m_force;       // writer: servo thread, reader: hand thread
};

} // namespace

// ---- planning (worker thread) ----

void planSession(SessionPlan& plan, const std::function<bool()>& cancelled, const std::function<void(double)>& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!plan.scene.part) throw InputError("session", "the part's trees are not built yet");
  if (plan.scene.part->mesh().empty()) throw InputError("session", "the part has no triangles");
  plan.tool.validate();
  if (plan.mode != Mode::Manual && plan.mode != Mode::Snap && plan.mode != Mode::Verify)
    throw InputError("session", "the live session runs manual, snap or verify");
  if (plan.device != "simulated" && plan.device != "mouse")
    throw InputError("session", "unknown device '" + plan.device + "' (simulated, mouse)");
  if (!(plan.speed_mm_s > 0) || !std::isfinite(plan.speed_mm_s)) throw InputError("session", "speed must be > 0");
  for (const auto& pass : plan.path.passes)
    for (const ClPoint& c : pass)
      if (!c.cl.allFinite()) throw InputError("session", "non-finite value in the CL path");
  for (const Posture& p : plan.test.postures)
    if (!p.position.allFinite() || !p.axis.allFinite() || p.axis.norm() < 1e-9)
      throw InputError("session", "bad posture in the test path (non-finite or zero axis)");
  const size_t n = plan.mode == Mode::Verify ? plan.test.postures.size() : plan.path.pointCount();
  if (plan.mode == Mode::Verify && n == 0)
    throw InputError("session", "verify needs a test path: select a session with postures first");
  if (plan.mode == Mode::Snap && n == 0) throw InputError("session", "snap mode needs a CL path: generate a strategy first");
  if (plan.mode == Mode::Manual && plan.device == "simulated" && n < 2)
    throw InputError("session", "the simulated operator traces the CL path: generate a strategy first");
  OrientParams orient = plan.orient;
  orient.cancelled = cancelled;
  orient.progress = [&progress](size_t done, size_t total) {
    if (progress && total) progress(double(done) / double(total));
  };
  plan.ghosts.assign(plan.mode == Mode::Snap ? n : 0, Vec3::UnitZ());
  plan.ghostValid.assign(plan.ghosts.size(), 0);
  plan.testCollides.assign(plan.mode == Mode::Verify ? n : 0, 0);
  if (plan.mode == Mode::Snap) {
    // The ghost tool: the solver's axis for every CL point, before the run (snap_mode.h).
    const OrientResult solved = solveOrientations(plan.scene, plan.tool, plan.path, orient);
    size_t k = 0;
    for (const auto& pass : solved.passes)
      for (const OrientedPoint& o : pass) {
        if (k >= n) break;
        plan.ghosts[k] = o.axis;
        plan.ghostValid[k] = o.solved;
        ++k;
      }
  }
  if (plan.mode == Mode::Verify) {
    SceneResult sr;
    for (size_t i = 0; i < n; ++i) {
      if (cancelled && (i & 63) == 0 && cancelled()) throw InputError("session", "cancelled");
      if (progress && (i & 63) == 0) progress(double(i) / double(n));
      const Posture& p = plan.test.postures[i];
      queryScene(plan.scene, plan.tool, p.position, p.axis.normalized(), ExactRequest{}, sr);
      plan.testCollides[i] = sr.collides;
    }
  }
  plan.planMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  plan.planned = true;
}

// ---- the simulated operator's hand thread ----

// Pen and hand in real time, and the hand's eyes: the logic of haptics/modes' session runner
// (runSession), driven by the mode status instead of a stepped loop.
class SessionLink::Hand {
public:
  Hand(const SessionPlan& plan, const DeviceSpec& spec, ModeController& ctrl, ServoLoop*& loop)
      : m_plan(plan), m_ctrl(ctrl), m_loop(loop), m_rng(plan.seed * 0x9E3779B97F4A7C15ull + 17) {
    m_flat = plan.mode == Mode::Verify ? flatten(plan.test) : flatten(plan.path);
    OperatorParams hp;
    hp.seed = plan.seed;
    hp.freezeLag_mm = 1e9; // the eyes decide when to turn the pen
    if (plan.mode != Mode::Manual) hp.pressForce_N = 0;
    m_reaction = hp.reactionDelay_s;
    m_params = hp;
    m_op = std::make_shared<SimOperator>(hp);
    m_pen = std::make_shared<SimPenDevice>(spec);
    m_pen->setOperator(m_op);
    m_pen->setClock(SimPenDevice::Clock::RealTime);
    m_pen->open();
    m_link = std::make_shared<LinkedPen>(spec);
    const Vec3 startAxis = plan.mode == Mode::Verify ? Vec3(m_flat.normal[0]) : Vec3::UnitZ();
    m_op->setPreferredAxis(startAxis);
    Vec3 start = m_flat.cl.empty() ? Vec3::Zero() : m_flat.cl[0];
    if (plan.mode == Mode::Manual && !m_flat.normal.empty()) start += 0.5 * m_flat.normal[0];
    m_start = start;
    m_startAxis = startAxis;
    m_pen->placeAt(start, startAxis);
    if (plan.mode == Mode::Manual) m_op->setPath(m_flat.cl, plan.speed_mm_s, 0.0);
    // The first reading, so the servo loop's first tick sees the pen where it is.
    DeviceState s;
    m_pen->read(s);
    m_link->m_state.write(s);
  }
  ~Hand() { stop(); }

  std::shared_ptr<LinkedPen> device() const { return m_link; }
  const Vec3& start() const { return m_start; }
  const Vec3& startAxis() const { return m_startAxis; }

  void startThread() {
    m_thread = std::thread([this] { run(); });
  }
  void stop() {
    m_stop = true;
    if (m_thread.joinable()) m_thread.join();
  }
  bool finished() const { return m_finished.load(); }
  // The mode status as the hand's eyes last read it (one reader: the GUI thread).
  TripleBuffer<ModeStatus>& status() { return m_status; }
  uint64_t oracleCalls() const { return m_oracleCalls.load(); }

private:
  void run() {
    using Clock = std::chrono::steady_clock;
    auto next = Clock::now();
    DeviceState s;
    while (!m_stop.load(std::memory_order_relaxed)) {
      next += std::chrono::microseconds(1000);
      const auto now = Clock::now();
      if (next < now - std::chrono::milliseconds(20)) next = now; // starved: do not race to catch up
      std::this_thread::sleep_until(next);
      const LinkedPen::Force& f = m_link->m_force.read();
      m_pen->writeForce(f.force, f.torque);
      m_pen->read(s);
      m_link->m_state.write(s);
      const ModeStatus& ms = m_ctrl.status();
      m_status.write(ms);
      if (ms.finished) m_finished = true;
      look(ms, s);
    }
  }

  void post(const ServoCommand& c) {
    if (m_loop) m_loop->post(c);
  }

  bool ask(const ModeStatus& ms, const Vec3& toolPos, const Vec3& axis, Vec3& out) {
    ++m_oracleCalls;
    if (m_plan.mode == Mode::Snap) {
      out = ms.ghostAxis;
      return ms.ghostValid;
    }
    const Vec3 near = m_plan.mode == Mode::Verify && ms.targetAxisValid ? ms.targetAxis : axis;
    OrientParams o = m_plan.orient;
    o.progress = nullptr;
    o.cancelled = nullptr;
    o.threads = 1;
    const AxisQuery q = bestFreeAxis(m_plan.scene, m_plan.tool, toolPos, near, o);
    ServoCommand c = userCommand(kModeSetGhost);
    for (int k = 0; k < 3; ++k) {
      c.values[k] = toolPos[k];
      c.values[3 + k] = q.axis[k];
    }
    c.values[6] = q.found ? 1 : 0;
    post(c);
    out = q.axis;
    return q.found;
  }

  // The eyes: one look per hand tick (see haptics/modes/session_runner.cpp for the model).
  void look(const ModeStatus& ms, const DeviceState& s) {
    const double t = m_pen->time();
    const Vec3 penAxis = s.axis();
    const bool manual = m_plan.mode == Mode::Manual, verify = m_plan.mode == Mode::Verify;
    const size_t n = m_flat.cl.size();
    if (!manual && ms.index != m_lastIndex && ms.index >= 0) {
      // Follow the lead to a new point (anticipated: no reaction delay).
      m_lastIndex = ms.index;
      m_op->setPath({m_op->intended(), ms.target}, m_plan.speed_mm_s, t - m_reaction);
      if (verify && ms.targetAxisValid) m_op->setPreferredAxis(ms.targetAxis);
      m_blockedSince = -1;
      m_answerAt = -1;
    }
    if (ms.paused) return;
    if (m_suspendedUntilFree && !ms.colliding) m_suspendedUntilFree = false;
    const bool blocked = manual ? (ms.frozen && !m_suspendedUntilFree) : (ms.colliding || ms.frozen);
    auto goOn = [&] {
      const size_t from = size_t(std::clamp(ms.index + 1, 0, int32_t(n) - 1));
      std::vector<Vec3> rest{m_op->intended()};
      rest.insert(rest.end(), m_flat.cl.begin() + long(from), m_flat.cl.end());
      m_op->setPath(std::move(rest), m_plan.speed_mm_s, t);
      m_handPaused = false;
    };
    if (blocked) {
      m_freeSince = -1;
      if (m_blockedSince < 0) {
        m_blockedSince = t;
        m_attempts = 0;
        m_nextLook = t + m_reaction;
        m_answerAt = -1;
      }
      if (m_answerAt < 0 && t >= m_nextLook) {
        Vec3 g;
        if (ask(ms, s.position, penAxis, g)) {
          m_answer = perturb(g, m_oracleErrorDeg * std::pow(0.5, m_attempts), m_rng);
          ++m_attempts;
          m_answerAt = t + m_params.oracleDelay_s;
        } else {
          m_answer = perturb(penAxis, std::uniform_real_distribution<double>(0, m_params.exploreConeDeg)(m_rng), m_rng);
          m_answerAt = t + m_reaction;
        }
      }
      if (m_answerAt >= 0 && t >= m_answerAt) {
        m_op->setPreferredAxis(m_answer);
        m_nextLook = t + deg2rad(modes::angleDeg(penAxis, m_answer)) / deg2rad(m_params.turnRate_deg_s) + m_reaction + 0.1;
        m_answerAt = -1;
      }
      if (t - m_blockedSince > m_giveUp_s) {
        // Snap/verify: skip the point. Manual: take the pen away and go on along the route.
        if (manual) {
          ServoCommand c;
          c.kind = ServoCommand::Kind::Release;
          post(c);
          if (m_handPaused) goOn();
          m_suspendedUntilFree = true;
        } else {
          post(userCommand(kModeSkip));
        }
        m_blockedSince = -1;
      }
    } else {
      m_blockedSince = -1;
      m_answerAt = -1;
      if (m_freeSince < 0) m_freeSince = t;
      if (manual && m_handPaused && t - m_freeSince >= m_reaction) goOn();
      if (!verify) m_op->setPreferredAxis(penAxis); // the hand keeps the axis it has
    }
    if (manual && !m_handPaused && t > m_op->pathEndTime() + m_reaction + 0.5) m_finished = true;
  }

  const SessionPlan& m_plan;
  ModeController& m_ctrl;
  ServoLoop*& m_loop;
  Flat m_flat;
  OperatorParams m_params;
  std::shared_ptr<SimOperator> m_op;
  std::shared_ptr<SimPenDevice> m_pen;
  std::shared_ptr<LinkedPen> m_link;
  TripleBuffer<ModeStatus> m_status;
  std::thread m_thread;
  std::atomic<bool> m_stop{false}, m_finished{false};
  std::atomic<uint64_t> m_oracleCalls{0};
  Vec3 m_start = Vec3::Zero(), m_startAxis = Vec3::UnitZ();
  // eyes
  std::mt19937_64 m_rng;
  double m_reaction = 0.2, m_giveUp_s = 6, m_oracleErrorDeg = 1.5;
  double m_blockedSince = -1, m_nextLook = 0, m_answerAt = -1, m_freeSince = 0;
  int m_attempts = 0;
  Vec3 m_answer = Vec3::UnitZ();
  int32_t m_lastIndex = -2;
  bool m_handPaused = false, m_suspendedUntilFree = false;
};

// ---- GUI thread ----

SessionLink::SessionLink() = default;

SessionLink::~SessionLink() { stop(); }

std::string SessionLink::statusText() const {
  const char* st = m_preparing ? "preparing (solver)" : m_state == State::Running ? "running" : m_state == State::Paused ? "paused" : "stopped";
  const Mode m = m_state == State::Stopped ? mode : m_plan.mode;
  const std::string dev = m_state == State::Stopped ? device : m_plan.device;
  char buf[240];
  std::snprintf(buf, sizeof buf, "%s session (%s controller), %s, %s, servo loop %s", modes::modeLabel(m),
                m_state == State::Stopped ? "haptics/modes" : m_stats.controller,
                dev == "mouse" ? "mouse stylus" : "simulated operator + pen", st, m_stats.realtime ? "SCHED_FIFO" : "normal priority");
  return buf;
}

bool SessionLink::launch(SessionPlan plan, std::string* why) {
  auto fail = [why](const std::string& text) {
    if (why) *why = text;
    return false;
  };
  if (m_state != State::Stopped) return fail("a session is running");
  if (!plan.planned) return fail("the session is not planned (planSession)");
  m_plan = std::move(plan);
  m_recorded.clear();
  m_haveFinished = false;
  m_stats = {};
  m_mode = {};
  const double r = m_plan.tool.radius();
  // The mode controller (haptics/modes).
  switch (m_plan.mode) {
  case Mode::Manual: m_controller = std::make_unique<ManualController>(r, ManualParams{}, flatten(m_plan.path).cl); break;
  case Mode::Snap: m_controller = std::make_unique<SnapController>(m_plan.path, SnapParams{}, m_plan.ghosts, m_plan.ghostValid); break;
  case Mode::Verify: m_controller = std::make_unique<VerifyController>(m_plan.test, m_plan.testCollides, VerifyParams{}); break;
  default: return fail("the live session runs manual, snap or verify");
  }
  // The device workspace, mapped onto the part: centred on it and large enough to hold it.
  const Flat flat = m_plan.mode == Mode::Verify ? flatten(m_plan.test) : flatten(m_plan.path);
  DeviceSpec spec = touchClassSpec();
  Box3 box = m_plan.scene.part->bounds();
  for (const Vec3& p : flat.cl) box.extend(p);
  spec.workspaceCentre = box.center();
  spec.workspace_mm = spec.workspace_mm.cwiseMax(box.size() + Vec3::Constant(4 * m_plan.tool.totalLength()));
  HapticDevicePtr dev;
  Vec3 at = flat.cl.empty() ? Vec3(box.center() + Vec3(0, 0, 0.5 * box.size().z() + 10)) : flat.cl.front();
  Vec3 atAxis = Vec3::UnitZ();
  if (m_plan.device == "mouse") {
    m_stylus = std::make_shared<StylusDevice>();
    m_stylus->open();
    m_stylus->setPose(at, Eigen::Quaterniond::Identity());
    dev = m_stylus;
  } else {
    m_hand = std::make_unique<Hand>(m_plan, spec, *m_controller, m_loopForHand);
    at = m_hand->start();
    atAxis = m_hand->startAxis();
    dev = m_hand->device();
  }
  m_sets = std::make_unique<LocalSetExchange>();
  m_collision = std::make_unique<TripleBuffer<CollisionState>>();
  ServoConfig cfg;
  m_loop = std::make_unique<ServoLoop>(dev, cfg);
  m_loop->setController(m_controller.get());
  m_loop->setLocalSets(m_sets.get());
  m_loop->setCollisionSource(m_collision.get());
  SceneWorkerConfig wc;
  wc.radius = r;
  wc.tool = m_plan.tool;
  m_worker = std::make_unique<SceneWorker>(m_plan.scene.part, *m_sets, wc, m_collision.get());
  m_worker->refresh(at, atAxis);
  m_worker->start(m_loop->workerPose());
  m_loop->start();
  m_loopForHand = m_loop.get();
  if (m_hand) m_hand->startThread();
  m_state = State::Running;
  return true;
}

void SessionLink::pause() {
  if (m_state != State::Running || !m_loop) return;
  m_loop->post(userCommand(kModePause));
  m_state = State::Paused;
}

void SessionLink::resume() {
  if (m_state != State::Paused || !m_loop) return;
  m_loop->post(userCommand(kModeResume));
  m_state = State::Running;
}

void SessionLink::stop() {
  if (m_state == State::Stopped) return;
  if (m_loop) m_loop->stop();
  if (m_hand) m_hand->stop();
  if (m_worker) m_worker->stop();
  if (m_loop) {
    Posture p;
    while (m_loop->popPosture(p)) m_recorded.push_back(p);
    m_finalStats = m_loop->stats();
  }
  if (m_controller) m_finalMode = m_hand ? m_hand->status().read() : m_controller->status();
  m_loopForHand = nullptr;
  m_hand.reset();
  m_worker.reset();
  m_loop.reset();
  m_controller.reset();
  m_sets.reset();
  m_collision.reset();
  m_stylus.reset();
  m_haveFinished = true;
  m_state = State::Stopped;
}

bool SessionLink::takeFinished(std::vector<Posture>& postures, ServoStats& stats) {
  if (!m_haveFinished) return false;
  m_haveFinished = false;
  postures = std::move(m_recorded);
  m_recorded.clear();
  stats = m_finalStats;
  return true;
}

ServoStats SessionLink::servoStats() const { return m_loop ? m_loop->stats() : m_finalStats; }

void SessionLink::setStylus(const Vec3& position, const Vec3& axis) {
  if (!m_stylus) return;
  const Eigen::Quaterniond q = Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), axis.normalized());
  m_stylus->setPose(position, q);
}

size_t SessionLink::update(ViewScene& scene, const std::function<void(const Posture&)>& onPosture) {
  if (m_state == State::Stopped || !m_loop) return 0;
  const ServoSnapshot& s = m_loop->snapshot();
  m_mode = m_hand ? m_hand->status().read() : m_controller->status();
  scene.toolPose = ToolPose{s.toolPosition, s.toolAxis.normalized()};
  scene.toolColliding = s.collision.valid && s.collision.collides;
  scene.device = s.device.position;
  if (s.proxyValid) scene.proxy = s.proxy;
  else scene.proxy.reset();
  if (m_mode.ghostValid) scene.ghost = ToolPose{m_mode.ghostPosition, m_mode.ghostAxis.normalized()};
  else scene.ghost.reset();
  if (m_mode.index >= 0 && m_plan.mode != Mode::Verify) scene.currentCl = m_mode.index;
  m_stats.servoRate_hz = s.rate_hz;
  m_stats.force_N = s.force_N.norm();
  m_stats.maxPeriodError_ms = s.maxPeriodError_ms;
  m_stats.ticks = s.tick;
  m_stats.overruns = s.overruns;
  m_stats.time_s = s.time_s;
  m_stats.realtime = s.realtime;
  m_stats.controller = s.controller;
  if (m_worker) m_stats.collisionUs = 1000.0 * m_worker->lastGatherMs();
  size_t n = 0;
  Posture p;
  const PartModel& part = *m_plan.scene.part;
  while (m_loop->popPosture(p)) {
    m_recorded.push_back(p);
    scene.postures.push_back(p);
    if (onPosture) onPosture(p);
    if (scene.machined.size() == part.mesh().triangles.size()) {
      m_changed.clear();
      markMachined(part, m_plan.tool, p, scene.machined, m_scratch, &m_changed);
      scene.machinedDirty.insert(scene.machinedDirty.end(), m_changed.begin(), m_changed.end());
    }
    ++n;
  }
  if (n) ++scene.posturesRevision;
  m_stats.recorded = m_recorded.size();
  // The mode came to the end of its path (or the manual hand to the end of its route): done.
  if (m_state == State::Running && (m_hand ? m_hand->finished() : m_mode.finished)) stop();
  return n;
}

} // namespace hc::views
