#include "haptics/servo_loop.h"
#include <algorithm>
#include <cmath>
#include <ctime>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

namespace hc {

namespace {

double nowSeconds() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

void sleepUntil(double t) {
  timespec ts;
  ts.tv_sec = time_t(t);
  ts.tv_nsec = long((t - double(ts.tv_sec)) * 1e9);
  if (ts.tv_nsec >= 1000000000L) { ts.tv_sec++; ts.tv_nsec -= 1000000000L; }
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

Vec3 clampNorm(const Vec3& v, double maxNorm) {
  const double n = v.norm();
  return n > maxNorm && n > 0 ? Vec3(v * (maxNorm / n)) : v;
}

} // namespace

SpinMarginRule::SpinMarginRule(const ServoConfig& cfg) : m_adaptive(cfg.adaptiveMargin) {
  const double period = 1.0 / cfg.rate_hz;
  m_period = period;
  m_min = std::clamp(cfg.spinMargin_us * 1e-6, 0.0, period);
  m_max = std::max(m_min, std::clamp(cfg.maxSpinFraction, 0.0, 1.0) * period);
  m_pad = std::max(0.0, cfg.marginPad_us) * 1e-6;
  // Per-tick decay of the latency peak: half of it is forgotten every marginHalfLife_s.
  m_decay = std::pow(0.5, period / std::max(period, cfg.marginHalfLife_s));
  m_margin = m_min;
}

double SpinMarginRule::settle() {
  if (m_adaptive) m_margin = std::clamp(m_peak + m_pad, m_min, m_max);
  return m_margin;
}

double SpinMarginRule::update(double latency_s) {
  // A stall longer than a period (the whole machine descheduled) says nothing about the timer:
  // it counts as one period, so the peak decays back within seconds.
  const double l = std::isfinite(latency_s) ? std::clamp(latency_s, 0.0, m_period) : 0.0;
  m_peak = std::max(l, m_peak * m_decay);
  return settle();
}

double SpinMarginRule::idle() {
  m_peak *= m_decay;
  return settle();
}

ServoLoop::ServoLoop(HapticDevicePtr device, const ServoConfig& config)
    : m_device(std::move(device)), m_cfg(config), m_emptySet(std::make_unique<LocalTriangleSet>()),
      m_commands(config.commandCapacity), m_postures(config.postureCapacity) {}

ServoLoop::~ServoLoop() { stop(); }

void ServoLoop::start() {
  if (m_running.exchange(true)) return;
  m_stop = false;
  m_thread = std::thread([this] { run(); });
}

void ServoLoop::stop() {
  m_stop = true;
  if (m_thread.joinable()) m_thread.join();
  m_running = false;
  if (m_device) m_device->writeForce(Vec3::Zero(), Vec3::Zero());
}

bool ServoLoop::post(const ServoCommand& cmd) {
  std::lock_guard<std::mutex> lock(m_postMutex);
  return m_commands.push(cmd);
}

void ServoLoop::stepOnce(double dt_s) {
  // A tick that comes more than a period late (a starved thread) counts as an overrun, as in run().
  const double period = 1.0 / m_cfg.rate_hz;
  const bool overrun = !(dt_s <= 2.0 * period);
  const double dt = std::isfinite(dt_s) && dt_s > 0 ? dt_s : period;
  tick(dt, std::abs(dt - period) * 1000.0, overrun);
  if (overrun) m_stats.overruns++;
}

void ServoLoop::run() {
  pthread_setname_np(pthread_self(), "hc-servo");
  if (m_cfg.lockMemory) m_memoryLocked = mlockall(MCL_CURRENT) == 0;
  {
    // Touch the stack the tick will use, so its first use is not a page fault.
    volatile char stackPages[64 * 1024];
    for (size_t i = 0; i < sizeof(stackPages); i += 4096) stackPages[i] = 0;
  }
  if (m_cfg.cpu >= 0 && m_cfg.cpu < CPU_SETSIZE) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(m_cfg.cpu, &set);
    m_pinned = pthread_setaffinity_np(pthread_self(), sizeof(set), &set) == 0;
  }
  if (m_cfg.realtimePriority) {
    sched_param sp{};
    sp.sched_priority = std::max(1, sched_get_priority_max(SCHED_FIFO) - 10);
    m_realtime = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
  }
  const double period = 1.0 / m_cfg.rate_hz;
  SpinMarginRule marginRule(m_cfg);
  m_margin_s = marginRule.margin_s();
  double next = nowSeconds() + period;
  double lastStart = -1;
  double firstStart = 0;
  while (!m_stop.load(std::memory_order_relaxed)) {
    const double wakeAt = next - m_margin_s;
    if (wakeAt > nowSeconds()) {
      sleepUntil(wakeAt);
      const double latency = nowSeconds() - wakeAt;
      m_stats.addWakeLatency(latency * 1e6);
      m_margin_s = marginRule.update(latency);
    } else {
      m_margin_s = marginRule.idle();
    }
    m_stats.maxSpinMargin_us = std::max(m_stats.maxSpinMargin_us, m_margin_s * 1e6);
    double start = nowSeconds();
    while (start < next) start = nowSeconds();
    const bool first = lastStart < 0;
    const double actual = first ? period : start - lastStart;
    const double periodErr_ms = std::abs(actual - period) * 1000.0;
    if (first) firstStart = start;
    lastStart = start;
    const bool late = start - next > period;
    const bool overrun = late || m_lastCompute_ms > period * 1000.0;
    tick(actual, periodErr_ms, overrun);
    const double end = nowSeconds();
    m_lastCompute_ms = (end - start) * 1000.0;
    m_stats.addTick(periodErr_ms, m_lastCompute_ms, first);
    if (overrun) m_stats.overruns++;
    m_stats.elapsed_s = start - firstStart;
    next += period;
    if (end > next + period) next = end + period; // fell behind: resynchronise
  }
}

void ServoLoop::tick(double dt_s, double periodError_ms, bool overrun) noexcept {
  const DeviceSpec& spec = m_device->spec();
  ServoInput in;
  in.tick = m_tick;
  in.time_s = m_time;
  in.dt_s = dt_s;
  in.spec = &spec;

  // Commands first, so a controller switch takes effect this tick.
  ServoCommand cmd;
  while (m_commands.pop(cmd)) {
    if (cmd.kind == ServoCommand::Kind::SetController) {
      if (m_controller && !m_enterPending) m_controller->exit();
      m_controller = cmd.controller;
      m_enterPending = true;
    } else if (m_controller) {
      m_controller->command(cmd);
    }
  }

  // 1. read
  m_device->read(m_state);
  in.device = m_state;
  in.local = m_localSets ? &m_localSets->read() : m_emptySet.get();
  if (m_collision) in.collision = m_collision->read();
  const bool deviceBad = m_state.status != DeviceStatus::Ok || !stateFinite(m_state);

  // 2. step
  m_out = ServoOutput{};
  m_out.toolPosition = m_state.position.allFinite() ? m_state.position : Vec3::Zero();
  m_out.toolAxis = Vec3::UnitZ();
  if (m_controller && !deviceBad) {
    if (m_enterPending) {
      m_controller->enter(in);
      m_enterPending = false;
    }
    m_controller->step(in, m_out);
  }

  // 3. watchdog, clamp, write
  Vec3 f = m_out.force_N, tq = m_out.torque_Nmm;
  const bool outBad = !f.allFinite() || !tq.allFinite();
  if (outBad || deviceBad) {
    f = m_lastForce; // ramp the last good force down
    tq = m_lastTorque;
  }
  const bool fault = outBad || deviceBad || overrun;
  if (fault) {
    if (!m_faulted) m_stats.watchdogTrips++;
    m_faulted = true;
    m_faultUntil = m_time + m_cfg.faultHold_s;
  } else if (m_time >= m_faultUntil) {
    m_faulted = false;
  }
  const double dt = std::clamp(dt_s, 0.0, 0.1);
  if (m_faulted) m_gain = std::max(0.0, m_gain - dt / std::max(1e-6, m_cfg.rampOut_s));
  else m_gain = std::min(1.0, m_gain + dt / std::max(1e-6, m_cfg.rampIn_s));

  f = clampNorm(f, spec.maxForce_N);
  tq = spec.dofForce >= 6 ? clampNorm(tq, spec.maxTorque_Nmm) : Vec3::Zero();
  if (!outBad && !deviceBad) {
    m_lastForce = f;
    m_lastTorque = tq;
  }
  Vec3 fw = f * m_gain;
  Vec3 tw = tq * m_gain;
  // Continuous-force limit: the running (exponential, ~continuousWindow_s) mean square of what
  // is sent never exceeds maxContinuous^2. A force is allowed in full while that budget lasts
  // (short peaks up to maxForce), and cut to what keeps the mean square at the limit after.
  if (spec.maxContinuousForce_N > 0) {
    const double a = std::clamp(dt / m_cfg.continuousWindow_s, 1e-9, 1.0);
    const double c2 = spec.maxContinuousForce_N * spec.maxContinuousForce_N;
    const double allowed2 = std::max(0.0, m_meanSq + (c2 - m_meanSq) / a);
    const double f2 = fw.squaredNorm();
    if (f2 > allowed2) fw *= std::sqrt(allowed2 / f2);
    m_meanSq += a * (fw.squaredNorm() - m_meanSq);
    if (!std::isfinite(m_meanSq)) m_meanSq = c2;
  }
  if (!fw.allFinite()) fw.setZero();
  if (!tw.allFinite()) tw.setZero();
  fw = clampNorm(fw, spec.maxForce_N);
  m_device->writeForce(fw, tw);

  if (m_out.record) {
    m_out.posture.force = fw;
    m_postures.push(m_out.posture);
  }

  ServoSnapshot& s = m_snap.back();
  s.tick = m_tick;
  s.time_s = m_time;
  s.device = m_state;
  s.toolPosition = m_out.toolPosition;
  s.toolAxis = m_out.toolAxis;
  s.proxyValid = m_out.proxyValid;
  s.proxy = m_out.proxy;
  s.contact = m_out.contact;
  s.frozen = m_out.frozen;
  s.force_N = fw;
  s.torque_Nmm = tw;
  s.gain = m_gain;
  s.collision = in.collision;
  s.controller = m_controller ? m_controller->name() : "none";
  s.lastPeriod_ms = dt_s * 1000.0;
  s.lastCompute_ms = m_lastCompute_ms;
  s.maxPeriodError_ms = std::max(m_stats.maxPeriodError_ms, periodError_ms);
  s.rate_hz = m_stats.rate_hz();
  s.overruns = m_stats.overruns;
  s.watchdogTrips = m_stats.watchdogTrips;
  s.realtime = m_realtime;
  s.spinMargin_us = m_margin_s * 1e6;
  m_snap.publish();

  WorkerPose& wp = m_workerPose.back();
  wp.valid = m_out.toolPosition.allFinite() && !deviceBad;
  wp.position = m_out.toolPosition;
  wp.axis = m_out.toolAxis.allFinite() ? m_out.toolAxis : Vec3::UnitZ();
  m_workerPose.publish();

  m_tick++;
  m_time += dt_s;
}

} // namespace hc
