#include "views/workbench.h"
#include "io/import/mesh_import.h"
#include "model/collision/collision_query.h"
#include "model/core/error.h"
#include "model/geom/shapes.h"
#include "views/picking.h"
#include "views/png_image.h"
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include "imgui.h"
#include "imgui_impl_glfw.h"
#include "imgui_impl_opengl3.h"
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>

namespace hc::views {

namespace {
using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

// Text of a label before "##" (ImGui's hidden id suffix).
std::string visibleLabel(const char* label) {
  std::string s(label);
  const auto p = s.find("##");
  return p == std::string::npos ? s : s.substr(0, p);
}
} // namespace

Workbench::Workbench(GuiOptions options) : m_options(std::move(options)) {
  m_start = Clock::now();
  settingsDir = settingsDirectory();
  std::string warning;
  settings = loadSettings(settingsDir, &warning);
  if (!warning.empty()) log(LogLevel::Warning, warning);
  scene.showEnlarged = settings.showEnlarged;
  scene.tool = Tool{};
  ++scene.toolRevision;
  jobs.onError = [this](const std::string& job, const std::string& msg) {
    log(LogLevel::Error, job + ": " + msg);
  };
  jobs.onFinished = [this](const std::string& job) { log(LogLevel::Info, job + ": done"); };
  if (!m_options.script.empty()) m_script = std::make_unique<GuiScript>(GuiScript::load(m_options.script));
}

Workbench::~Workbench() {
  m_closing = true;
  closeProject();
}

double Workbench::elapsed_s() const { return std::chrono::duration<double>(Clock::now() - m_start).count(); }

void Workbench::log(LogLevel level, const std::string& text) {
  logLines.push_back({level, elapsed_s(), text});
  if (logLines.size() > 2000) logLines.pop_front();
  if (level == LogLevel::Error) std::cerr << "hapticam gui: " << text << "\n";
}

bool Workbench::button(const char* label) {
  const bool clicked = ImGui::Button(label);
  if (!m_pendingPress.empty() && visibleLabel(label) == m_pendingPress) {
    m_pendingPress.clear();
    m_pressHit = true;
    return true;
  }
  return clicked;
}

bool Workbench::consumeTab(const char* tab) {
  if (m_tabRequest == tab) {
    m_tabRequest.clear();
    return true;
  }
  return false;
}

// ---- the document: a project (views/project_link.h) ----

bool Workbench::projectCommand(const std::string& what, const std::function<void(Project&)>& fn) {
  if (!project) {
    log(LogLevel::Error, what + ": no project open");
    return false;
  }
  if (sessionBusy()) {
    log(LogLevel::Warning, what + ": stop the session first");
    return false;
  }
  bool ok = true;
  try {
    // One undo step under the panel's own label (nested Project calls join it).
    Project& p = *project;
    p.command(what, [&] { fn(p); });
  } catch (const std::exception& e) {
    log(LogLevel::Error, what + ": " + e.what());
    ok = false;
  }
  syncFromProject(true);
  return ok;
}

void Workbench::undo() { stepHistory(false); }
void Workbench::redo() { stepHistory(true); }

void Workbench::stepHistory(bool forward) {
  const std::string what = forward ? "redo" : "undo";
  if (sessionBusy()) {
    log(LogLevel::Warning, what + ": stop the session first");
    return;
  }
  if (!project || !(forward ? project->canRedo() : project->canUndo())) return;
  try {
    log(LogLevel::Info, what + " " + (forward ? project->redo() : project->undo()));
  } catch (const std::exception& e) {
    log(LogLevel::Error, what + ": " + e.what());
  }
  syncFromProject(true);
}

namespace {
template <typename R>
bool hasId(const std::vector<R>& v, ProjectId id) {
  return id != 0 && std::any_of(v.begin(), v.end(), [id](const R& r) { return r.id == id; });
}
} // namespace

void Workbench::syncFromProject(bool reload) {
  if (!project) return;
  Project& p = *project;
  // Metadata (ids, names, counts) here; the payloads (meshes, CL path, postures) are read on a
  // worker over a second, read-only connection and installed when they arrive (readProject).
  ProjectRead need;
  try {
    lists.parts = p.parts(false);
    lists.fixtures = p.parts(true);
    lists.tools = p.tools();
    lists.machines = p.machines();
    lists.strategies = p.strategies();
    lists.sessions = p.sessions();
    lists.toolPaths = p.toolPaths();
    ++lists.revision;
    // Part.
    const auto& parts = lists.parts;
    if (!hasId(parts, current.part)) current.part = parts.empty() ? 0 : parts.back().id;
    if (current.part != m_shownPart) {
      m_shownPart = current.part;
      need.part = true;
      need.partId = current.part;
      m_shownSession = -1;
    }
    // Fixtures.
    std::vector<ProjectId> fixtureIds;
    for (const auto& f : lists.fixtures) fixtureIds.push_back(f.id);
    if (fixtureIds != m_shownFixtures) {
      m_shownFixtures = fixtureIds;
      need.fixtures = true;
      need.fixtureIds = fixtureIds;
    }
    // Strategy (of the current part) before the tool: a strategy names its tool.
    const auto& strategies = lists.strategies;
    const bool strategyOk = std::any_of(strategies.begin(), strategies.end(), [&](const StrategyRecord& s) {
      return s.id == current.strategy && (s.partId == current.part || s.partId == 0);
    });
    if (!strategyOk) {
      current.strategy = 0;
      for (const auto& s : strategies)
        if (s.partId == current.part || s.partId == 0) current.strategy = s.id;
    }
    const auto& tools = lists.tools;
    if (!hasId(tools, current.tool)) {
      current.tool = tools.empty() ? 0 : tools.front().id;
      for (const auto& s : strategies)
        if (s.id == current.strategy && hasId(tools, s.toolId)) current.tool = s.toolId;
    }
    std::string spec = toolSpec(Tool{});
    for (const auto& t : tools)
      if (t.id == current.tool) spec = t.spec;
    if (current.tool != m_shownTool || spec != m_shownToolSpec) {
      m_shownTool = current.tool;
      m_shownToolSpec = spec;
      scene.tool = current.tool ? parseToolSpec(spec) : Tool{};
      ++scene.toolRevision;
      m_shownSession = -1; // the reach changed: mark again
    }
    if (reload || current.strategy != m_shownStrategy) {
      m_shownStrategy = current.strategy;
      need.path = true;
      need.strategyId = current.strategy;
      for (const auto& s : strategies)
        if (s.id == current.strategy) need.strategyKind = s.kind;
    }
    // Session (of the current part); a running session owns the postures shown.
    if (session.state() == SessionLink::State::Stopped) {
      const auto& sessions = lists.sessions;
      const bool sessionOk = std::any_of(sessions.begin(), sessions.end(), [&](const SessionRecord& s) {
        return s.id == current.session && (s.partId == current.part || s.partId == 0);
      });
      if (!sessionOk) {
        current.session = 0;
        for (const auto& s : sessions)
          if (s.partId == current.part || s.partId == 0) current.session = s.id;
      }
      if (reload || current.session != m_shownSession) {
        m_shownSession = current.session;
        need.postures = true;
        need.sessionId = current.session;
      }
    }
    // Edit menu.
    history = {};
    const auto h = p.history();
    for (const auto& e : h) {
      if (e.onRedoStack) ++history.redoCount;
      else {
        ++history.undoCount;
        history.undoLabel = e.label;
      }
    }
    if (!h.empty() && h.back().onRedoStack) history.redoLabel = h.back().label;
  } catch (const std::exception& e) {
    log(LogLevel::Error, p.path() + ": " + e.what());
  }
  readProject(need);
}

void Workbench::readProject(ProjectRead need) {
  if (m_readPending) {
    // A newer read supersedes the one in flight: it takes over what that one was to read.
    const ProjectRead& o = m_pendingRead;
    if (o.part && !need.part) {
      need.part = true;
      need.partId = o.partId;
    }
    if (o.fixtures && !need.fixtures) {
      need.fixtures = true;
      need.fixtureIds = o.fixtureIds;
    }
    if (o.path && !need.path) {
      need.path = true;
      need.strategyId = o.strategyId;
      need.strategyKind = o.strategyKind;
    }
    if (o.postures && !need.postures) {
      need.postures = true;
      need.sessionId = o.sessionId;
    }
  }
  if (!need.part && !need.fixtures && !need.path && !need.postures) return;
  if (!project || m_closing) return;
  m_pendingRead = need;
  m_readPending = true;
  const uint64_t gen = ++m_readGeneration;
  const std::string path = project->path();
  jobs.start("read project", [this, path, need, gen](JobContext& ctx) -> JobRunner::Apply {
    auto got = std::make_shared<ProjectPayload>();
    try {
      OpenOptions oo;
      oo.readOnly = true;
      oo.integrityCheck = false; // checked when the document was opened
      Project q = Project::open(path, oo);
      // Parts and fixtures come with their k-DOP trees from the project's cache (checked against
      // the mesh; missing or stale: built here, off the GUI thread; this connection stores none).
      if (need.part && need.partId) {
        got->partRecord = q.part(need.partId);
        got->model = q.loadPartModel(need.partId, {}, &got->treesNote);
        got->mesh = got->model->mesh();
      }
      ctx.progress(0.5);
      if (need.fixtures)
        for (ProjectId id : need.fixtureIds) {
          if (ctx.cancelled()) throw JobCancelled{};
          got->fixtureModels.push_back(q.loadPartModel(id));
          got->fixtures.push_back(got->fixtureModels.back()->mesh());
        }
      if (need.path && need.strategyId) got->path = q.loadClPath(need.strategyId);
      if (need.postures && need.sessionId) got->postures = q.loadPostures(need.sessionId);
    } catch (const std::exception& e) {
      // A read overtaken by a newer command (its rows gone meanwhile) is no error: the newer
      // read brings the state. Only the newest read reports.
      const std::string msg = e.what();
      return [this, gen, msg, path] {
        if (gen != m_readGeneration) return;
        m_readPending = false;
        log(LogLevel::Error, "read project: " + path + ": " + msg);
      };
    }
    return [this, need, gen, got] {
      if (gen != m_readGeneration) return; // superseded by a newer read
      m_readPending = false;
      installPayload(need, std::move(*got));
    };
  });
}

void Workbench::installPayload(const ProjectRead& need, ProjectPayload got) {
  if (need.part) {
    const auto rep = m_partReports.find(need.partId);
    part = rep != m_partReports.end() ? rep->second : PartState{};
    if (need.partId) {
      if (rep == m_partReports.end()) {
        part.name = got.partRecord.name;
        part.sourceFile = got.partRecord.sourceFile;
        part.report.triangles = part.report.trianglesRead = got.mesh.triangleCount();
        part.report.uniqueVertices = part.report.verticesRead = got.mesh.vertexCount();
        part.report.bbox = boundingBox(got.mesh);
      }
      scene.setPart(std::move(got.mesh), got.partRecord.name);
    } else {
      scene.setPart(TriMesh{}, "");
    }
    // A model built by the import job is kept, else the one read with the mesh; without either
    // frame() builds one on a worker.
    if (!part.model && got.model) {
      part.model = std::move(got.model);
      if (!got.treesNote.empty()) log(LogLevel::Info, "part '" + got.partRecord.name + "': " + got.treesNote);
    }
    if (part.model) m_partModelRevision = scene.partRevision;
    fitAll();
  }
  if (need.fixtures) {
    scene.fixtures = std::move(got.fixtures);
    ++scene.fixturesRevision;
    fixtureModels = std::move(got.fixtureModels);
  }
  if (need.path) {
    scene.clPath = std::move(got.path);
    if (!need.strategyKind.empty()) scene.clPath.strategy = need.strategyKind;
    ++scene.pathRevision;
    scene.currentCl = -1;
  }
  if (need.postures || need.part) {
    if (session.state() == SessionLink::State::Stopped) {
      if (need.postures) scene.postures = std::move(got.postures);
      ++scene.posturesRevision;
      if (scene.selectedPosture >= int(scene.postures.size())) scene.selectedPosture = -1;
      postureEdit.of = -2;
      m_machinedPending = true;
    }
  }
}

void Workbench::selectCurrent(const DocIds& ids) {
  if (session.state() != SessionLink::State::Stopped) {
    log(LogLevel::Warning, "select: stop the session first");
    return;
  }
  const bool newPart = ids.part != current.part;
  current = ids;
  syncFromProject(false);
  if (newPart) fitAll();
}

void Workbench::recomputeMachined() {
  m_machinedPending = false;
  const PartModelPtr model = part.model;
  const Tool tool = scene.tool;
  auto postures = std::make_shared<std::vector<Posture>>(scene.postures);
  const uint64_t partRev = scene.partRevision, postRev = scene.posturesRevision;
  jobs.start("mark machined", [this, model, tool, postures, partRev, postRev](JobContext& ctx) -> JobRunner::Apply {
    std::vector<uint8_t> flags(model->mesh().triangles.size(), 0);
    std::vector<uint32_t> scratch;
    for (size_t i = 0; i < postures->size(); ++i) {
      if (i % 256 == 0) {
        if (ctx.cancelled()) throw JobCancelled{};
        ctx.progress(double(i) / double(postures->size()));
      }
      markMachined(*model, tool, (*postures)[i], flags, scratch);
    }
    return [this, flags = std::move(flags), partRev, postRev] {
      if (scene.partRevision != partRev || scene.posturesRevision != postRev || flags.size() != scene.machined.size())
        return;
      for (uint32_t t = 0; t < flags.size(); ++t) scene.setMachined(t, flags[t] != 0);
    };
  });
}

void Workbench::closeProject() {
  if (session.state() != SessionLink::State::Stopped || m_recorder) {
    // Nothing recorded is lost: the session is stored before the project closes.
    session.stop();
    recordFinishedSession();
  }
  std::vector<Posture> dropped;
  ServoStats st;
  session.takeFinished(dropped, st);
  if (!project) return;
  const std::string path = project->path();
  project.reset();
  if (projectScratch) removeProjectFiles(path);
  projectScratch = false;
}

void Workbench::installProject(std::unique_ptr<Project> p, bool scratch) {
  closeProject();
  project = std::move(p);
  projectScratch = scratch;
  current = {};
  m_partReports.clear();
  m_shownPart = m_shownTool = m_shownStrategy = m_shownSession = -1;
  m_shownFixtures.assign(1, -1);
  m_shownToolSpec.clear();
  m_readPending = false;
  ++m_readGeneration;
  lists = {};
  scene.postures.clear();
  scene.selectedPosture = -1;
  scene.toolPose.reset();
  scene.proxy.reset();
  scene.device.reset();
  syncFromProject(true);
  fitAll();
}

void Workbench::newDocument() {
  jobs.cancelAll();
  try {
    const std::string path = scratchProjectPath();
    installProject(std::make_unique<Project>(Project::create(path, ProjectMeta{"untitled", "mm", "", ""})), true);
    log(LogLevel::Info, "new document");
  } catch (const std::exception& e) {
    log(LogLevel::Error, std::string("new document: ") + e.what());
  }
}

void Workbench::saveAs(const std::string& path) {
  if (!project) return;
  std::error_code ec;
  if (std::filesystem::exists(path, ec)) {
    log(LogLevel::Error, path + ": exists already (choose a new name)");
    return;
  }
  try {
    copyProject(*project, path);
    const DocIds keep = current;
    (void)keep;
    installProject(std::make_unique<Project>(Project::open(path)), false);
    settings.addRecent(path);
    log(LogLevel::Info, "saved as " + path);
  } catch (const std::exception& e) {
    removeProjectFiles(path);
    log(LogLevel::Error, path + ": " + e.what());
  }
}

// Adds an imported or generated part as one undo step and makes it current.
void Workbench::addPartToProject(TriMesh mesh, PartState st, const std::string& hash) {
  ProjectId id = 0;
  const std::string name = st.name;
  projectCommand("import part '" + name + "'", [&](Project& p) {
    PartInput in;
    in.name = name;
    in.sourceFile = st.sourceFile;
    in.contentHash = hash;
    in.mesh = std::move(mesh);
    id = p.addPart(in);
    m_partReports[id] = st;
    current.part = id;
  });
  fitAll();
}

void Workbench::openSample(const std::string& name) {
  if (name != "impeller" && name != "mould")
    throw InputError("sample", "unknown sample '" + name + "' (impeller, mould)");
  jobs.start("sample " + name, [this, name](JobContext& ctx) -> JobRunner::Apply {
    const auto t0 = Clock::now();
    TriMesh mesh = name == "impeller" ? makeImpeller() : makeMouldSurface(20000);
    ctx.progress(0.5);
    auto model = PartModel::build(mesh);
    PartState st;
    st.name = name;
    st.sourceFile = "gen:" + name;
    st.report.triangles = st.report.trianglesRead = mesh.triangleCount();
    st.report.uniqueVertices = st.report.verticesRead = mesh.vertexCount();
    st.report.bbox = boundingBox(mesh);
    st.importMs = msSince(t0);
    st.model = model;
    return [this, mesh = std::move(mesh), st = std::move(st)]() mutable {
      addPartToProject(std::move(mesh), std::move(st), "");
    };
  });
}

void Workbench::importPart(const std::string& path) {
  jobs.start("import " + std::filesystem::path(path).filename().string(),
             [this, path](JobContext& ctx) -> JobRunner::Apply {
               ImportResult r = importMesh(path);
               if (r.mesh.empty()) throw InputError(path, "the file holds no usable triangles");
               if (ctx.cancelled()) throw JobCancelled{};
               const std::string hash = hashFile(path);
               ctx.progress(0.6);
               auto model = PartModel::build(r.mesh);
               PartState st;
               st.name = std::filesystem::path(path).stem().string();
               st.sourceFile = path;
               st.report = r.report;
               st.warnings = r.warnings;
               st.importMs = r.importMs;
               st.model = model;
               return [this, mesh = std::move(r.mesh), st = std::move(st), path, hash]() mutable {
                 addPartToProject(std::move(mesh), std::move(st), hash);
                 settings.addRecent(path);
               };
             });
}

void Workbench::openPath(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    log(LogLevel::Error, path + ": no such file");
    return;
  }
  if (!looksLikeProject(path)) {
    importPart(path);
    return;
  }
  // Open (integrity check, migration) on a worker; the Project moves to the GUI thread after.
  jobs.start("open " + std::filesystem::path(path).filename().string(), [this, path](JobContext&) -> JobRunner::Apply {
    auto opened = std::make_shared<Project>(Project::open(path));
    return [this, opened, path] {
      installProject(std::make_unique<Project>(std::move(*opened)), false);
      settings.addRecent(path);
      log(LogLevel::Info, "opened " + path);
    };
  });
}

void Workbench::setTool(const Tool& tool, const std::string& label, bool asNew) {
  std::string spec;
  try {
    spec = toolSpec(tool);
    parseToolSpec(spec);
  } catch (const std::exception& e) {
    log(LogLevel::Error, label + ": " + e.what());
    return;
  }
  projectCommand(label, [&](Project& p) {
    if (current.tool && !asNew) p.editTool(current.tool, p.toolRecord(current.tool).name, spec);
    else current.tool = p.addTool("tool " + std::to_string(p.tools().size() + 1), spec);
  });
}

void Workbench::addStrategy(ClPath path, const std::string& kind) {
  projectCommand("generate " + kind, [&](Project& p) {
    StrategyInput s;
    s.name = kind + " " + std::to_string(p.strategies().size() + 1);
    s.kind = kind;
    s.paramsJson = path.paramsJson.empty() ? "{}" : path.paramsJson;
    s.partId = current.part;
    s.toolId = current.tool;
    s.path = std::move(path);
    current.strategy = p.addStrategy(s);
  });
}

void Workbench::editStrategy(ClPath path, const std::string& kind) {
  if (!current.strategy) {
    addStrategy(std::move(path), kind);
    return;
  }
  const ProjectId id = current.strategy;
  projectCommand("edit strategy", [&](Project& p) {
    const StrategyRecord r = p.strategy(id);
    StrategyInput s;
    s.name = r.name;
    s.kind = kind;
    s.paramsJson = path.paramsJson.empty() ? "{}" : path.paramsJson;
    s.partId = r.partId;
    s.toolId = current.tool;
    s.path = std::move(path);
    p.editStrategy(id, s);
  });
}

void Workbench::setPostures(std::vector<Posture> postures, const std::string& label) {
  if (m_readPending) {
    log(LogLevel::Warning, label + ": the session's postures are still being read; try again");
    return;
  }
  if (!current.session) {
    log(LogLevel::Warning, label + ": no session (record one first)");
    return;
  }
  projectCommand(label, [&](Project& p) { p.replaceSessionPostures(current.session, postures, label); });
}

bool Workbench::sessionBusy() const {
  return session.state() != SessionLink::State::Stopped || sessionPreparing() || m_recorder != nullptr;
}

bool Workbench::sessionPreparing() const {
  if (!m_sessionJob) return false;
  for (const auto& j : jobs.running())
    if (j.id == m_sessionJob) return true;
  return false;
}

bool Workbench::startSession() {
  if (session.state() == SessionLink::State::Paused) {
    session.resume();
    log(LogLevel::Info, "session resumed");
    return true;
  }
  if (sessionBusy()) return false;
  if (!project) {
    log(LogLevel::Warning, "session: no project open");
    return false;
  }
  if (!part.model) {
    log(LogLevel::Warning, "session: the part's trees are still being built");
    return false;
  }
  SessionPlan plan;
  plan.mode = session.mode;
  plan.device = session.device;
  plan.speed_mm_s = session.speed_mm_s;
  plan.seed = session.seed;
  plan.scene.part = part.model;
  plan.scene.fixtures = fixtureModels;
  plan.tool = scene.tool;
  plan.path = scene.clPath;
  if (plan.mode == Mode::Verify) plan.test.postures = scene.postures; // the shown session is the test path
  plan.orient.maxTiltDeg = 45;
  plan.orient.tiltSteps = 9;
  const uint64_t partRev = scene.partRevision;
  m_sessionJob = jobs.start(std::string("prepare ") + modes::modeLabel(plan.mode) + " session",
                            [this, plan, partRev](JobContext& ctx) mutable -> JobRunner::Apply {
    planSession(plan, [&ctx] { return ctx.cancelled(); }, [&ctx](double f) { ctx.progress(f); });
    if (ctx.cancelled()) throw JobCancelled{};
    return [this, plan = std::move(plan), partRev]() mutable {
      if (scene.partRevision != partRev) {
        log(LogLevel::Warning, "session: the part changed while it was prepared; press Start again");
        return;
      }
      std::string why;
      const double planMs = plan.planMs;
      const Mode mode = plan.mode;
      const auto l0 = Clock::now();
      if (!session.launch(std::move(plan), &why)) {
        log(LogLevel::Warning, "session: " + why);
        return;
      }
      scene.postures.clear();
      ++scene.posturesRevision;
      scene.selectedPosture = -1;
      char buf[160];
      std::snprintf(buf, sizeof buf, "%s session started (prepared in %.0f ms off the GUI thread, launched in %.1f ms)",
                    modes::modeLabel(mode), planMs, msSince(l0));
      log(LogLevel::Info, buf);
    };
  });
  return true;
}

void Workbench::pushSessionPosture(const Posture& p) {
  if (!project) return;
  if (!m_recorder) {
    // The session's row and its undo step open with the first posture (no empty sessions).
    SessionInput in;
    in.name = std::string(modes::modeLabel(session.runningMode())) + " session " + std::to_string(project->sessions().size() + 1);
    in.mode = session.runningMode();
    in.partId = current.part;
    in.toolId = current.tool;
    in.strategyId = current.strategy;
    in.state = SessionState::Recording;
    try {
      const auto r0 = Clock::now();
      m_recorder = project->startRecording(in);
      log(LogLevel::Info, "recording into the project (opened in " + std::to_string(msSince(r0)) + " ms)");
    } catch (const std::exception& e) {
      log(LogLevel::Error, std::string("record session: ") + e.what());
      return;
    }
    m_recorderPushed = 0;
  }
  while (!m_recorder->push(p)) m_recorder->flush();
  ++m_recorderPushed;
}

void Workbench::recordFinishedSession() {
  std::vector<Posture> postures;
  ServoStats st;
  if (!session.takeFinished(postures, st)) return;
  // Postures the servo ring still held at stop: into the recording too.
  for (size_t i = m_recorderPushed; i < postures.size(); ++i) pushSessionPosture(postures[i]);
  if (!m_recorder) {
    log(LogLevel::Warning, "session stopped: nothing recorded");
    syncFromProject(true);
    return;
  }
  const ModeStatus& ms = session.finalModeStatus();
  nlohmann::json stats;
  stats["servo_rate_hz"] = st.rate_hz();
  stats["ticks"] = st.ticks;
  stats["overruns"] = st.overruns;
  stats["max_period_error_ms"] = st.maxPeriodError_ms;
  stats["p99_period_error_ms"] = st.periodErrorQuantile_ms(0.99);
  stats["p999_period_error_ms"] = st.periodErrorQuantile_ms(0.999);
  stats["max_compute_ms"] = st.maxCompute_ms;
  stats["device"] = session.device;
  stats["mode"] = modes::modeLabel(session.runningMode());
  stats["postures"] = postures.size();
  stats["cl_total"] = ms.total;
  stats["skipped"] = ms.skipped;
  stats["collisions_met"] = ms.collisionsMet;
  stats["frozen_s"] = ms.frozen_s;
  stats["live"] = true;
  const ProjectId id = m_recorder->sessionId();
  try {
    m_recorder->finish(SessionState::Done, stats.dump());
    if (!m_recorder->lastError().empty()) log(LogLevel::Error, "record session: " + m_recorder->lastError());
  } catch (const std::exception& e) {
    log(LogLevel::Error, std::string("record session: ") + e.what());
  }
  m_recorder.reset();
  m_recorderPushed = 0;
  current.session = id;
  syncFromProject(true);
  char buf[200];
  std::snprintf(buf, sizeof buf, "session recorded: %zu postures, servo %.1f Hz over %.1f s, p99 period error %.3f ms, %llu overruns",
                postures.size(), st.rate_hz(), st.elapsed_s, st.periodErrorQuantile_ms(0.99),
                static_cast<unsigned long long>(st.overruns));
  log(LogLevel::Info, buf);
}

void Workbench::selectPosture(int index, bool jump) {
  if (index < 0 || index >= int(scene.postures.size())) {
    scene.selectedPosture = -1;
    return;
  }
  scene.selectedPosture = index;
  if (jump) jumpTo(scene.postures[size_t(index)].position, scene.postures[size_t(index)].axis);
}

void Workbench::jumpTo(const Vec3& position, const Vec3& axis) {
  scene.toolPose = ToolPose{position, axis.norm() > 0 ? Vec3(axis.normalized()) : Vec3::UnitZ()};
  camera.target = position;
}

void Workbench::fitAll() {
  Box3 b;
  if (!scene.part.empty()) b = boundingBox(scene.part);
  for (const auto& f : scene.fixtures) {
    const Box3 fb = boundingBox(f);
    if (!fb.empty()) {
      b.extend(fb.min);
      b.extend(fb.max);
    }
  }
  if (b.empty()) return;
  camera.fitAll(b);
}

void Workbench::loadPartNow(TriMesh mesh, const std::string& name) {
  if (!project) newDocument();
  PartState st;
  st.name = name;
  st.sourceFile = "(generated)";
  st.report.triangles = st.report.trianglesRead = mesh.triangleCount();
  st.report.uniqueVertices = st.report.verticesRead = mesh.vertexCount();
  st.report.bbox = boundingBox(mesh);
  st.model = PartModel::build(mesh);
  addPartToProject(std::move(mesh), std::move(st), "");
}

void Workbench::takeScreenshot(const std::string& path) { m_pendingScreenshots.push_back(path); }

void Workbench::writeScreenshotNow(const std::string& path) {
  int w = 0, h = 0;
  glfwGetFramebufferSize(m_window, &w, &h);
  RgbImage img;
  img.width = w;
  img.height = h;
  img.rgb.resize(size_t(w) * size_t(h) * 3);
  std::vector<uint8_t> raw(img.rgb.size());
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, w, h, GL_RGB, GL_UNSIGNED_BYTE, raw.data());
  for (int y = 0; y < h; ++y)
    std::copy_n(&raw[size_t(h - 1 - y) * size_t(w) * 3], size_t(w) * 3, &img.rgb[size_t(y) * size_t(w) * 3]);
  try {
    std::filesystem::path p(path);
    if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path());
    writePng(path, img);
    log(LogLevel::Info, "screenshot " + path + " (" + std::to_string(w) + "x" + std::to_string(h) + ")");
  } catch (const std::exception& e) {
    log(LogLevel::Error, e.what());
    m_exitCode = 2;
  }
}

void Workbench::computeCSpace(int clIndex) {
  const ClPoint* cl = scene.clPoint(clIndex);
  if (!cl || !part.model || cspace.computing) return;
  cspace.computing = true;
  const Vec3 ref = cl->cl;
  const Tool tool = scene.tool;
  const PartModelPtr model = part.model;
  const int tilts = 16, azimuths = 48;
  const double maxTilt = cspace.maxTiltDeg;
  jobs.start("c-space map", [=, this](JobContext& ctx) -> JobRunner::Apply {
    std::vector<uint8_t> cells(size_t(tilts) * size_t(azimuths), 0);
    for (int i = 0; i < tilts; ++i) {
      if (ctx.cancelled()) throw JobCancelled{};
      const double tilt = deg2rad(maxTilt * double(i) / double(tilts - 1));
      for (int j = 0; j < azimuths; ++j) {
        const double az = 2.0 * kPi * double(j) / azimuths;
        const Vec3 axis(std::sin(tilt) * std::cos(az), std::sin(tilt) * std::sin(az), std::cos(tilt));
        cells[size_t(i) * size_t(azimuths) + size_t(j)] = exactCollides(*model, tool, ref, axis) ? 1 : 0;
      }
      ctx.progress(double(i + 1) / tilts);
    }
    return [this, cells = std::move(cells), clIndex, tilts, azimuths] {
      cspace.cells = cells;
      cspace.tilts = tilts;
      cspace.azimuths = azimuths;
      cspace.clIndex = clIndex;
      cspace.computing = false;
      cspace.textureDirty = true;
    };
  });
}

// ---- the frame ----

int Workbench::run() {
  glfwSetErrorCallback([](int code, const char* text) { std::cerr << "glfw error " << code << ": " << text << "\n"; });
  if (!glfwInit())
    throw std::runtime_error("cannot start GLFW: no display? (run under xvfb-run, or set DISPLAY)");
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_DOUBLEBUFFER, GLFW_TRUE);
  const int w = m_options.width > 0 ? m_options.width : settings.windowWidth;
  const int h = m_options.height > 0 ? m_options.height : settings.windowHeight;
  m_window = glfwCreateWindow(w, h, "hapticam", nullptr, nullptr);
  if (!m_window) {
    glfwTerminate();
    throw std::runtime_error("cannot open an OpenGL 3.3 core window");
  }
  glfwMakeContextCurrent(m_window);
  glfwSwapInterval(m_options.vsync ? 1 : 0);
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr; // the layout is ours, saved in settings.json
  ImGui::StyleColorsDark();
  ImGui::GetStyle().WindowRounding = 0;
  ImGui_ImplGlfw_InitForOpenGL(m_window, true);
  ImGui_ImplOpenGL3_Init("#version 330");
  log(LogLevel::Info, "OpenGL: " + glDescription());
  int rc = 0;
  try {
    m_renderer = std::make_unique<SceneRenderer>();
    if (!project) newDocument();
    if (!m_options.project.empty()) openPath(m_options.project);
    uint64_t limit = m_options.frames >= 0 ? uint64_t(m_options.frames) : ~0ull;
    while (!m_quit && !glfwWindowShouldClose(m_window) && m_frame < limit) frame();
    if (!m_options.screenshot.empty()) {
      // One-shot: finish pending jobs (bounded), draw once more and save.
      const auto t0 = Clock::now();
      while (jobs.busy() && msSince(t0) < 120000) frame();
      takeScreenshot(m_options.screenshot);
      frame();
    }
    rc = m_exitCode;
  } catch (...) {
    jobs.cancelAll();
    closeProject();
    m_renderer.reset();
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
    glfwDestroyWindow(m_window);
    glfwTerminate();
    throw;
  }
  jobs.cancelAll();
  while (jobs.busy()) {
    jobs.poll();
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  // A session still running at exit is recorded like a stopped one (nothing is lost).
  m_closing = true;
  session.stop();
  recordFinishedSession();
  closeProject();
  if (m_options.saveSettings) {
    glfwGetWindowSize(m_window, &settings.windowWidth, &settings.windowHeight);
    settings.showEnlarged = scene.showEnlarged;
    std::string err;
    if (!saveSettings(settings, settingsDir, &err)) std::cerr << "hapticam gui: settings not saved: " << err << "\n";
  }
  m_renderer.reset();
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
  glfwDestroyWindow(m_window);
  glfwTerminate();
  m_window = nullptr;
  return rc;
}

void Workbench::frame() {
  const auto t0 = Clock::now();
  glfwPollEvents();
  jobs.poll();
  stepScript();
  session.setPreparing(sessionPreparing());
  session.update(scene, [this](const Posture& p) { pushSessionPosture(p); });
  if (session.state() == SessionLink::State::Stopped) recordFinishedSession();
  if (onFrame) onFrame(*this);
  if (part.model == nullptr && !scene.part.empty() && m_partModelRevision != scene.partRevision) rebuildPartModel();
  if (m_machinedPending && part.model && !scene.part.empty()) recomputeMachined();

  ImGui_ImplOpenGL3_NewFrame();
  ImGui_ImplGlfw_NewFrame();
  ImGui::NewFrame();
  handleShortcuts();
  drawMenuBar();
  drawPanels();
  fileDialog.draw();
  handleViewportInput();
  drawViewportOverlay();
  ImGui::Render();
  const double guiMs = msSince(t0);

  const auto t1 = Clock::now();
  int fbW = 0, fbH = 0, winW = 0, winH = 0;
  glfwGetFramebufferSize(m_window, &fbW, &fbH);
  glfwGetWindowSize(m_window, &winW, &winH);
  const float sx = winW > 0 ? float(fbW) / float(winW) : 1.0f, sy = winH > 0 ? float(fbH) / float(winH) : 1.0f;
  glViewport(0, 0, fbW, fbH);
  glDisable(GL_SCISSOR_TEST);
  glClearColor(0.1f, 0.1f, 0.12f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  lastRender = m_renderer->render(scene, camera, settings.colours, int(viewX * sx), int(viewY * sy), int(viewW * sx),
                                  int(viewH * sy), fbH);
  ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
  glFinish();
  const double renderMs = msSince(t1);
  for (const auto& p : m_pendingScreenshots) writeScreenshotNow(p);
  m_pendingScreenshots.clear();
  glfwSwapBuffers(m_window);
  lastTiming = {guiMs, renderMs, msSince(t0)};
  if (recordTimings) timings.push_back(lastTiming);
  ++m_frame;
  // A scripted press must find its button within a few frames.
  if (!m_pendingPress.empty() && --m_pressFramesLeft <= 0) {
    std::cerr << "hapticam gui: " << (m_script ? m_script->where() : std::string("script")) << ": no button '"
              << m_pendingPress << "' on screen\n";
    m_pendingPress.clear();
    requestQuit(1);
  }
}

void Workbench::rebuildPartModel() {
  m_partModelRevision = scene.partRevision;
  auto mesh = std::make_shared<TriMesh>(scene.part);
  const uint64_t rev = scene.partRevision;
  jobs.start("build k-DOP trees", [this, mesh, rev](JobContext&) -> JobRunner::Apply {
    auto model = PartModel::build(*mesh);
    return [this, model, rev] {
      if (scene.partRevision == rev) part.model = model;
    };
  });
}

void Workbench::handleShortcuts() {
  ImGuiIO& io = ImGui::GetIO();
  if (io.WantTextInput) return; // Ctrl+Z inside a text field edits the text
  if (io.KeyCtrl && ImGui::IsKeyPressed(GLFW_KEY_Z, false)) {
    if (io.KeyShift) redo();
    else undo();
  }
  if (io.KeyCtrl && ImGui::IsKeyPressed(GLFW_KEY_Y, false)) redo();
  if (io.KeyCtrl && ImGui::IsKeyPressed(GLFW_KEY_O, false))
    fileDialog.show(FileDialog::Kind::Open, "Open", {}, [this](const std::string& p) { openPath(p); }, &jobs);
  if (!io.KeyCtrl && ImGui::IsKeyPressed(GLFW_KEY_F, false) && !io.WantCaptureKeyboard) fitAll();
}

void Workbench::drawMenuBar() {
  if (!ImGui::BeginMainMenuBar()) return;
  if (ImGui::BeginMenu("File")) {
    if (ImGui::MenuItem("New")) newDocument();
    if (ImGui::MenuItem("Open...", "Ctrl+O"))
      fileDialog.show(FileDialog::Kind::Open, "Open", {}, [this](const std::string& p) { openPath(p); }, &jobs);
    if (ImGui::MenuItem("Save as..."))
      fileDialog.show(FileDialog::Kind::Save, "Save as", {"hcp"}, [this](const std::string& p) { saveAs(p); }, &jobs);
    if (ImGui::BeginMenu("Recent", !settings.recentFiles.empty())) {
      for (const auto& r : settings.recentFiles)
        if (ImGui::MenuItem(r.c_str())) {
          const std::string p = r;
          openPath(p);
          break;
        }
      ImGui::EndMenu();
    }
    if (ImGui::MenuItem("Import part..."))
      fileDialog.show(FileDialog::Kind::Open, "Import part", {"stl", "obj", "ply", "off", "dxf", "wrl", "3mf", "gltf", "glb"},
                      [this](const std::string& p) { importPart(p); }, &jobs);
    if (ImGui::BeginMenu("Sample")) {
      if (ImGui::MenuItem("Impeller")) openSample("impeller");
      if (ImGui::MenuItem("Mould surface")) openSample("mould");
      ImGui::EndMenu();
    }
    ImGui::Separator();
    if (ImGui::MenuItem("Quit")) requestQuit(0);
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("Edit")) {
    const std::string u = "Undo " + history.undoLabel, r = "Redo " + history.redoLabel;
    if (ImGui::MenuItem(u.c_str(), "Ctrl+Z", false, history.undoCount > 0)) undo();
    if (ImGui::MenuItem(r.c_str(), "Ctrl+Y", false, history.redoCount > 0)) redo();
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("View")) {
    if (ImGui::MenuItem("Fit all", "F")) fitAll();
    for (const char* v : {"front", "back", "left", "right", "top", "bottom", "iso"})
      if (ImGui::MenuItem(v)) camera.setStandardView(parseStandardView(v));
    ImGui::MenuItem("Enlarged body", nullptr, &scene.showEnlarged);
    ImGui::MenuItem("Postures as tools", nullptr, &scene.posturesAsTools);
    ImGui::EndMenu();
  }
  ImGui::EndMainMenuBar();
}

static bool beginFixedWindow(const char* name, float x, float y, float w, float h) {
  ImGui::SetNextWindowPos(ImVec2(x, y), ImGuiCond_Always);
  ImGui::SetNextWindowSize(ImVec2(std::max(w, 1.0f), std::max(h, 1.0f)), ImGuiCond_Always);
  return ImGui::Begin(name, nullptr,
                      ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse |
                          ImGuiWindowFlags_NoBringToFrontOnFocus | ImGuiWindowFlags_NoTitleBar);
}

static void tab(Workbench& wb, const char* name, void (*draw)(Workbench&)) {
  const ImGuiTabItemFlags flags = wb.consumeTab(name) ? ImGuiTabItemFlags_SetSelected : 0;
  if (ImGui::BeginTabItem(name, nullptr, flags)) {
    ImGui::BeginChild(name);
    draw(wb);
    ImGui::EndChild();
    ImGui::EndTabItem();
  }
}

void Workbench::drawPanels() {
  const ImGuiIO& io = ImGui::GetIO();
  const float W = io.DisplaySize.x, H = io.DisplaySize.y;
  const float top = ImGui::GetFrameHeight();
  const float statusH = ImGui::GetFrameHeight() + 6;
  // Panels adapt to the window: side columns keep their width up to a third of it each.
  const float left = std::min(settings.leftPanelWidth, W * 0.3f);
  const float right = std::min(settings.rightPanelWidth, W * 0.3f);
  const float bottom = std::min(settings.bottomPanelHeight, (H - top - statusH) * 0.35f);
  const float midW = std::max(W - left - right, 1.0f);
  const float bodyH = H - top - statusH;

  if (beginFixedWindow("##left", 0, top, left, bodyH)) {
    if (ImGui::BeginTabBar("lefttabs")) {
      tab(*this, "Project", drawProjectPanel);
      tab(*this, "Part", drawPartInfoPanel);
      tab(*this, "Tool", drawToolPanel);
      tab(*this, "Strategy", drawStrategyPanel);
      ImGui::EndTabBar();
    }
  }
  ImGui::End();
  if (beginFixedWindow("##right", W - right, top, right, bodyH)) {
    if (ImGui::BeginTabBar("righttabs")) {
      tab(*this, "Session", drawSessionPanel);
      tab(*this, "Postures", drawPosturePanel);
      tab(*this, "Filters", drawFilterPanel);
      tab(*this, "Verify", drawVerifyPanel);
      tab(*this, "Export", drawExportPanel);
      ImGui::EndTabBar();
    }
  }
  ImGui::End();
  if (beginFixedWindow("##bottom", left, H - statusH - bottom, midW, bottom)) {
    if (ImGui::BeginTabBar("bottomtabs")) {
      tab(*this, "Log", drawLogPanel);
      tab(*this, "C-space", drawCSpacePanel);
      ImGui::EndTabBar();
    }
  }
  ImGui::End();
  if (beginFixedWindow("##status", 0, H - statusH, W, statusH)) drawStatusBar(*this);
  ImGui::End();
  viewX = left;
  viewY = top;
  viewW = midW;
  viewH = std::max(bodyH - bottom, 1.0f);
}

void Workbench::drawViewportOverlay() {
  ImDrawList* dl = ImGui::GetForegroundDrawList();
  char buf[256];
  std::snprintf(buf, sizeof buf, "%s  %zu tris  %zu machined  %zu postures", scene.partName.empty() ? "(no part)" : scene.partName.c_str(),
                scene.part.triangleCount(), scene.machinedCount(), scene.postures.size());
  dl->AddText(ImVec2(viewX + 8, viewY + 6), IM_COL32(230, 230, 230, 255), buf);
  // Axis triad in the lower-left corner of the viewport.
  const ImVec2 o(viewX + 40, viewY + viewH - 40);
  const Vec3 axes[3] = {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ()};
  const ImU32 cols[3] = {IM_COL32(230, 70, 70, 255), IM_COL32(70, 200, 70, 255), IM_COL32(90, 120, 255, 255)};
  const char* names[3] = {"X", "Y", "Z"};
  for (int i = 0; i < 3; ++i) {
    const double sx = axes[i].dot(camera.right()), sy = axes[i].dot(camera.up());
    const ImVec2 e(o.x + float(26 * sx), o.y - float(26 * sy));
    dl->AddLine(o, e, cols[i], 2.0f);
    dl->AddText(e, cols[i], names[i]);
  }
}

void Workbench::handleViewportInput() {
  const ImGuiIO& io = ImGui::GetIO();
  const double mx = io.MousePos.x, my = io.MousePos.y;
  const bool inside = mx >= viewX && mx < viewX + viewW && my >= viewY && my < viewY + viewH;
  if (!m_dragging && inside && !io.WantCaptureMouse) {
    if (io.MouseWheel != 0.0f) camera.zoom(io.MouseWheel);
    for (int b = 0; b < 3; ++b)
      if (ImGui::IsMouseClicked(b)) {
        m_dragging = true;
        m_dragButton = b;
        m_dragStartX = m_lastX = mx;
        m_dragStartY = m_lastY = my;
        m_dragMoved = false;
      }
  }
  if (!m_dragging) return;
  const double dx = mx - m_lastX, dy = my - m_lastY;
  m_lastX = mx;
  m_lastY = my;
  if (std::abs(mx - m_dragStartX) + std::abs(my - m_dragStartY) > 3) m_dragMoved = true;
  if (m_dragMoved) {
    if (m_dragButton == 0 && !io.KeyShift) camera.orbit(dx, dy);
    else camera.pan(dx, dy, viewH);
  }
  if (!ImGui::IsMouseDown(m_dragButton)) {
    if (!m_dragMoved && m_dragButton == 0 && !scene.part.empty()) {
      const Ray ray = camera.rayThroughPixel(mx - viewX, my - viewY, viewW, viewH);
      const PickHit hit = part.model ? pickWithTree(scene.part, part.model->triangleTree(), ray)
                                     : pickBruteForce(scene.part, ray);
      if (hit.hit) {
        scene.picked = hit.point;
        char buf[160];
        std::snprintf(buf, sizeof buf, "picked (%.3f, %.3f, %.3f) on triangle %d (%zu tested)", hit.point.x(),
                      hit.point.y(), hit.point.z(), hit.triangle, hit.trianglesTested);
        log(LogLevel::Info, buf);
        if (session.device == "mouse") session.setStylus(hit.point + scene.tool.radius() * Vec3::UnitZ(), Vec3::UnitZ());
      }
    }
    m_dragging = false;
    m_dragButton = -1;
  }
}

} // namespace hc::views
