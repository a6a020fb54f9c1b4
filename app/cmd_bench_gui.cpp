// hapticam bench gui: the workbench's frame times on a 140k-triangle part in a real window (under
// xvfb-run: Mesa's software renderer), the GUI thread's own time per frame apart from rendering,
// the same while a long job runs on a worker, and the 1 kHz servo loop's statistics while a
// snap session with the simulated operator runs beside the GUI for a scripted time.
// (Built only with the workbench; app/nogui/cmd_gui_absent.cpp says so otherwise.)
#ifdef HC_HAVE_GUI
#include "app/command.h"
#include "model/core/error.h"
#include "model/geom/shapes.h"
#include "model/strategy/strategies.h"
#include "views/workbench.h"
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

namespace {

using hc::app::Args;
using hc::views::FrameTiming;

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = q * double(v.size() - 1);
  const size_t i = size_t(pos);
  const double f = pos - double(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

std::vector<double> column(const std::vector<FrameTiming>& t, double FrameTiming::*m) {
  std::vector<double> v;
  for (const auto& x : t) v.push_back(x.*m);
  return v;
}

struct Phase {
  const char* name;
  std::vector<FrameTiming> t;
  nlohmann::json json() const {
    nlohmann::json j;
    const auto f = column(t, &FrameTiming::frameMs), g = column(t, &FrameTiming::guiMs), r = column(t, &FrameTiming::renderMs);
    j["frames"] = t.size();
    j["frame_ms_median"] = quantile(f, 0.5);
    j["frame_ms_p95"] = quantile(f, 0.95);
    j["gui_ms_median"] = quantile(g, 0.5);
    j["gui_ms_p95"] = quantile(g, 0.95);
    j["gui_ms_max"] = g.empty() ? 0.0 : *std::max_element(g.begin(), g.end());
    j["render_ms_median"] = quantile(r, 0.5);
    return j;
  }
  void print() const {
    const auto f = column(t, &FrameTiming::frameMs), g = column(t, &FrameTiming::guiMs), r = column(t, &FrameTiming::renderMs);
    std::printf("  %-34s %5zu frames  frame median %7.2f p95 %7.2f ms | gui median %6.3f p95 %6.3f max %6.3f ms | render median %7.2f ms\n",
                name, t.size(), quantile(f, 0.5), quantile(f, 0.95), quantile(g, 0.5), quantile(g, 0.95),
                g.empty() ? 0.0 : *std::max_element(g.begin(), g.end()), quantile(r, 0.5));
  }
};

int runBenchGui(Args& a) {
  const long frames = a.integer("frames", 120);
  const long triangles = a.integer("triangles", 140000);
  const double servoSeconds = a.number("servo-seconds", 30.0);
  const long sessionPoints = a.integer("session-points", 400);
  const bool json = a.flag("json");
  const int width = int(a.integer("width", 1600)), height = int(a.integer("height", 900));
  a.finish();
  if (frames < 1) throw hc::InputError("argument", "--frames must be >= 1");
  if (triangles < 2) throw hc::InputError("argument", "--triangles must be >= 2");
  if (sessionPoints < 2) throw hc::InputError("argument", "--session-points must be >= 2");
  if (!(servoSeconds >= 0) || servoSeconds > 3600) throw hc::InputError("argument", "--servo-seconds must be in [0, 3600]");
  hc::views::GuiOptions o;
  o.frames = -1;
  o.width = width;
  o.height = height;
  o.saveSettings = false;
  o.vsync = false;
  hc::views::Workbench wb(o);
  wb.newDocument();
  wb.loadPartNow(hc::makeMouldSurface(size_t(triangles)), "mould");

  // Phases, driven from the frame loop:
  //  idle:    N frames, the camera turning and 64 triangles machined per frame (every frame
  //           redraws and uploads an incremental colour change, as during a session);
  //  job:     frames while a zig-zag strategy over the whole part is generated on a worker;
  //  prepare: frames while the snap session's solver runs on a worker (ghost tools);
  //  session: servoSeconds with the snap session on the 1 kHz servo loop, the frames going on.
  enum class Step { Idle, Job, Prepare, Session, Done } step = Step::Idle;
  Phase idle{"idle (camera turning, marking)", {}}, job{"strategy job on a worker", {}}, prep{"session solver on a worker", {}},
      sess{"snap session on the servo loop", {}};
  double sessionStart = -1;
  double worstGuiMs = 0, worstGuiAt_s = 0; // the session's slowest GUI-thread frame, and when
  hc::ServoStats servo;
  size_t recorded = 0;
  std::string failure;
  uint64_t idleFrom = 5;
  wb.onFrame = [&](hc::views::Workbench& w) {
    w.camera.orbit(2.0, 0.0);
    const uint64_t f = w.frameIndex();
    const uint32_t n = uint32_t(w.scene.machined.size());
    switch (step) {
    case Step::Idle:
      for (uint32_t i = 0; i < 64 && n > 0; ++i) w.scene.setMachined(uint32_t((f * 64 + i) * 7919 % n), true);
      if (f > idleFrom) idle.t.push_back(w.lastTiming);
      if (f >= idleFrom + uint64_t(frames)) {
        const hc::PartModelPtr model = w.part.model;
        const hc::Tool tool = w.scene.tool;
        const long keep = sessionPoints;
        w.jobs.start("strategy zigzag", [&w, model, tool, keep](hc::views::JobContext& ctx) -> hc::views::JobRunner::Apply {
          hc::ZigzagParams zp;
          zp.stepover = 2.0;
          zp.step = 1.0;
          hc::StrategyCallbacks cb;
          cb.progress = [&ctx](double x) { ctx.progress(x); };
          hc::ClPath path = hc::zigzagPath(hc::DropCutter(model, tool), zp, cb);
          // The session follows the first passes (keep CL points).
          hc::ClPath head = path;
          head.passes.clear();
          size_t count = 0;
          for (const auto& pass : path.passes) {
            if (count >= size_t(keep)) break;
            head.passes.push_back(pass);
            if (count + pass.size() > size_t(keep)) head.passes.back().resize(size_t(keep) - count);
            count += head.passes.back().size();
          }
          return [&w, head = std::move(head)]() mutable { w.addStrategy(std::move(head), "zigzag"); };
        });
        step = Step::Job;
      }
      break;
    case Step::Job:
      if (w.jobs.busy()) {
        job.t.push_back(w.lastTiming);
        break;
      }
      if (servoSeconds <= 0 || w.scene.clPath.pointCount() < 2) {
        if (servoSeconds > 0) failure = "no CL path for the session";
        step = Step::Done;
        w.requestQuit(0);
        break;
      }
      w.session.mode = hc::Mode::Snap;
      w.session.device = "simulated";
      w.session.speed_mm_s = 30;
      if (!w.startSession()) {
        failure = "the session did not start (see the log)";
        step = Step::Done;
        w.requestQuit(1);
        break;
      }
      step = Step::Prepare;
      break;
    case Step::Prepare:
      if (w.session.state() == hc::views::SessionLink::State::Running) {
        sessionStart = w.elapsed_s();
        step = Step::Session;
      } else if (!w.sessionPreparing()) {
        failure = "the session did not start (see the log)";
        step = Step::Done;
        w.requestQuit(1);
      } else {
        prep.t.push_back(w.lastTiming);
      }
      break;
    case Step::Session:
      sess.t.push_back(w.lastTiming);
      if (w.lastTiming.guiMs > worstGuiMs) {
        worstGuiMs = w.lastTiming.guiMs;
        worstGuiAt_s = w.elapsed_s() - sessionStart;
      }
      if (w.elapsed_s() - sessionStart >= servoSeconds || w.session.state() == hc::views::SessionLink::State::Stopped) {
        servo = w.session.servoStats();
        w.session.stop();
        servo = w.session.servoStats();
        recorded = w.session.stats().recorded;
        step = Step::Done;
        w.requestQuit(0);
      }
      break;
    case Step::Done: break;
    }
  };
  const int rc = wb.run();
  if (!failure.empty()) {
    for (const auto& l : wb.logLines)
      if (l.level != hc::views::LogLevel::Info) std::cerr << "  log: " << l.text << "\n";
    throw std::runtime_error("bench gui: " + failure);
  }
  const size_t tris = wb.scene.part.triangleCount();
  if (json) {
    nlohmann::json j;
    j["triangles"] = tris;
    j["window"] = {width, height};
    j["idle"] = idle.json();
    j["job"] = job.json();
    j["prepare"] = prep.json();
    if (servoSeconds > 0) {
      j["session"] = sess.json();
      j["servo_elapsed_s"] = servo.elapsed_s;
      j["servo_ticks"] = servo.ticks;
      j["servo_rate_hz"] = servo.rate_hz();
      j["servo_period_error_ms_p50"] = servo.periodErrorQuantile_ms(0.5);
      j["servo_period_error_ms_p99"] = servo.periodErrorQuantile_ms(0.99);
      j["servo_period_error_ms_p999"] = servo.periodErrorQuantile_ms(0.999);
      j["servo_period_error_ms_max"] = servo.maxPeriodError_ms;
      j["servo_tick_compute_ms_p99"] = servo.computeQuantile_ms(0.99);
      j["servo_tick_compute_ms_max"] = servo.maxCompute_ms;
      j["servo_overruns"] = servo.overruns;
      j["servo_watchdog_trips"] = servo.watchdogTrips;
      j["postures_recorded"] = recorded;
      j["session_gui_ms_worst"] = worstGuiMs;
      j["session_gui_ms_worst_at_s"] = worstGuiAt_s;
    }
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf("bench gui: %zu triangles, window %dx%d (gui = GUI-thread work apart from rendering)\n", tris, width, height);
    idle.print();
    job.print();
    prep.print();
    if (servoSeconds > 0) {
      sess.print();
      std::printf("  servo loop over %.1f s with the GUI running: %llu ticks, %.1f Hz\n", servo.elapsed_s,
                  static_cast<unsigned long long>(servo.ticks), servo.rate_hz());
      std::printf("    period error p50 %.3f / p99 %.3f / p99.9 %.3f / max %.3f ms; tick compute p99 %.3f / max %.3f ms\n",
                  servo.periodErrorQuantile_ms(0.5), servo.periodErrorQuantile_ms(0.99), servo.periodErrorQuantile_ms(0.999),
                  servo.maxPeriodError_ms, servo.computeQuantile_ms(0.99), servo.maxCompute_ms);
      std::printf("    slowest GUI-thread frame of the session: %.3f ms at %.2f s after its start\n", worstGuiMs, worstGuiAt_s);
      std::printf("    %llu overruns, %llu watchdog trips, %zu postures recorded\n", static_cast<unsigned long long>(servo.overruns),
                  static_cast<unsigned long long>(servo.watchdogTrips), recorded);
    }
  }
  return rc;
}

hc::app::CommandRegistrar s_bench{{"bench gui", "frame and GUI-thread times of the workbench; servo loop beside the GUI",
                                   "bench gui [--frames N] [--triangles N] [--servo-seconds S] [--session-points N] [--json]\n"
                                   "          [--width W --height H]\n"
                                   "  Renders hc::makeMouldSurface(N) (default 140000) for N frames (default 120) with the\n"
                                   "  camera turning and 64 triangles machined per frame; then frames while a zig-zag strategy\n"
                                   "  is generated on a worker; then a snap session with the simulated operator on the 1 kHz\n"
                                   "  servo loop over its first N CL points (default 400) for S s (default 30, 0 = none), the\n"
                                   "  frames going on. Prints frame, GUI-thread (apart from rendering) and render medians per\n"
                                   "  phase, and the servo loop's rate, period error p50/p99/p99.9/max and tick times.\n"
                                   "  Needs a display (xvfb-run -a -s \"-screen 0 1600x900x24\" for Mesa's software renderer).",
                                   runBenchGui}};

} // namespace
#endif
