// Runs a shell command inside a virtual X display (xvfb-run) and returns the command's own exit
// status, not xvfb-run's. xvfb-run has exit codes of its own (1: Xvfb did not start, 5: its
// temporary directory could not be removed afterwards), and under `ctest -j` two `xvfb-run -a`
// can race for one display number; neither says anything about the program under test. So the
// command runs from a script that writes its status to a file; if the file is missing the
// display never came up, and the run is tried again (three times at most).
#pragma once
#include <sys/wait.h>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace hc::testing {

inline bool haveXvfb() { return std::system("command -v xvfb-run >/dev/null 2>&1") == 0; }

// `command` is one shell command line (environment assignments, redirections allowed);
// `scratch` a folder for the script and status file. Returns the command's exit status, or -1
// when no display could be started.
inline int runInWindow(const std::string& command, const std::filesystem::path& scratch,
                       const std::string& screen = "1600x1000x24") {
  std::filesystem::create_directories(scratch);
  const std::filesystem::path script = scratch / "window_run.sh";
  const std::filesystem::path status = scratch / "window_run.status";
  {
    std::ofstream s(script);
    s << "#!/bin/sh\n" << command << "\necho $? > '" << status.string() << "'\n";
  }
  for (int attempt = 0; attempt < 3; ++attempt) {
    std::filesystem::remove(status);
    const std::string cmd = "xvfb-run -a -s \"-screen 0 " + screen + "\" sh '" + script.string() + "'";
    (void)std::system(cmd.c_str());
    std::ifstream in(status);
    int rc = -1;
    if (in >> rc) return rc;
  }
  return -1;
}

} // namespace hc::testing
