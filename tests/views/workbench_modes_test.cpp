// The live session in a real window (xvfb-run) for every hand mode of haptics/modes: on the
// generated mould sample with a zig-zag strategy made through the strategy panel, a manual
// session with the simulated operator (ManualController), then a verify session replaying it
// (VerifyController, which ends by itself once every test posture is done), then the mouse
// stylus in manual mode. Each recorded session is one "record session" undo step.
#include <gtest/gtest.h>
#include "window_run.h"
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace fs = std::filesystem;


TEST(WorkbenchModes, LiveManualVerifyAndMouseSessionsRecordSlow) {
  if (!hc::testing::haveXvfb()) GTEST_SKIP() << "xvfb-run is missing";
  const fs::path dir = fs::path(HC_TEST_TMP) / "views_modes";
  fs::remove_all(dir);
  fs::create_directories(dir / "config");
  std::ofstream(dir / "modes.json") << R"({"steps": [
  {"sample": "mould"}, {"wait": "jobs"}, {"frames": 2}, {"wait": "jobs"},
  {"tab": "Strategy"}, {"strategy": {"kind": "zigzag", "stepover": 10, "step": 2}}, {"press": "Generate"},
  {"frames": 2}, {"wait": "jobs"}, {"expect": {"clPointsMin": 100}},
  {"tab": "Session"}, {"device": "simulated"}, {"speed": 10},
  {"mode": "manual"}, {"press": "Start"}, {"frames": 2}, {"wait": "jobs"}, {"expect": {"sessionRunning": true}},
  {"seconds": 4}, {"press": "Stop"}, {"frames": 2}, {"wait": "jobs"},
  {"print": "manual"},
  {"expect": {"posturesMin": 5, "machinedMin": 10, "sessionsMin": 1, "undoLabel": "record session 'manual"}},
  {"mode": "verify"}, {"speed": 40}, {"press": "Start"}, {"frames": 2}, {"wait": "jobs"}, {"expect": {"sessionRunning": true}},
  {"wait": "session", "timeout_s": 30}, {"frames": 2}, {"wait": "jobs"},
  {"print": "verify"},
  {"expect": {"sessionRunning": false, "posturesMin": 5, "sessionsMin": 2, "undoLabel": "record session 'verify", "noErrors": true}},
  {"device": "mouse"}, {"mode": "manual"}, {"press": "Start"}, {"frames": 2}, {"wait": "jobs"}, {"expect": {"sessionRunning": true}},
  {"pick": [300, 250]}, {"frames": 20}, {"press": "Stop"}, {"frames": 2}, {"wait": "jobs"},
  {"expect": {"sessionRunning": false, "noErrors": true}},
  {"quit": 0}
]})";
  const std::string cmd = "HAPTICAM_CONFIG_DIR=" + (dir / "config").string() + " " +
                          std::string(HC_BINARY) + " gui --script " + (dir / "modes.json").string() +
                          " --width 1280 --height 800 > " + (dir / "gui.log").string() + " 2>&1";
  const int rc = hc::testing::runInWindow(cmd, dir);
  std::ifstream in(dir / "gui.log");
  const std::string log((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_EQ(rc, 0) << log;
  EXPECT_NE(log.find("manual session started"), std::string::npos) << log;
  EXPECT_NE(log.find("verify session started"), std::string::npos) << log;
}
