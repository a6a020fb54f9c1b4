// hapticam gui: the workbench window (`hapticam bench gui` is app/cmd_bench_gui.cpp).
#include "app/command.h"
#include "model/core/error.h"
#include "views/workbench.h"
#include <filesystem>
#include <iostream>

namespace {

using hc::app::Args;

int runGui(Args& a) {
  hc::views::GuiOptions o;
  if (auto p = a.optionalPositional()) o.project = *p;
  o.script = a.option("script", "");
  o.screenshot = a.option("screenshot", "");
  o.frames = int(a.integer("frames", -1));
  o.width = int(a.integer("width", 0));
  o.height = int(a.integer("height", 0));
  o.vsync = !a.flag("no-vsync");
  a.finish();
  if (o.frames < -1) throw hc::InputError("argument", "--frames must be >= 0");
  if (!o.project.empty() && !std::filesystem::exists(o.project))
    throw hc::InputError(o.project, "no such file");
  if (!o.script.empty() || !o.screenshot.empty() || o.frames >= 0) o.vsync = false;
  hc::views::Workbench wb(o); // loads the script: a bad one is an InputError (exit 2) before any window
  return wb.run();
}

hc::app::CommandRegistrar s_gui{{"gui", "open the workbench window (Dear ImGui + OpenGL 3.3)",
                                 "gui [PROJECT|PART] [--script FILE.json] [--screenshot OUT.png] [--frames N]\n"
                                 "       [--width W --height H] [--no-vsync]\n"
                                 "  Opens the workbench. --script plays a JSON script of GUI steps (see views/gui_script.h);\n"
                                 "  --frames N quits after N frames, --screenshot saves the window as PNG at the end.\n"
                                 "  Needs a display (under CI: xvfb-run -a -s \"-screen 0 1600x900x24\").",
                                 runGui}};
} // namespace
