// The simulated operator's eyes (haptics/modes/operator_eyes.h) on their own, fed hand-made mode
// statuses instead of a servo loop: they follow the lead, ask the oracle after the reaction
// delay and skip a point held red too long; in manual they mark CL points done only by free
// records near them, go back for the open ones and end once every one is done; a pause the user
// made stops them. Expected times come from the arm's parameters, not from the eyes.
#include "haptics/modes/operator_eyes.h"
#include "model/core/error.h"
#include "model/geom/shapes.h"
#include <gtest/gtest.h>

using namespace hc;

namespace {

// A flat 100 x 100 mm plate at z = 0 and a ball-end tool: a posture 3 mm above it is free.
struct Plate {
  CollisionScene scene;
  Tool tool = parseToolSpec("ball:d=6,flute=10,shank=6,holder=20x30,clearance=0.2");
  Plate() { scene.part = PartModel::build(makeHeightField([](double, double) { return 0.0; }, 0, 100, 0, 100, 20, 20)); }
};

const Plate& plate() {
  static const Plate p;
  return p;
}

// Ten CL points 1 mm apart along x, 3 mm above the plate (the ball's centre on the CL surface).
ClPath line() {
  ClPath path;
  path.passes.emplace_back();
  for (int i = 0; i < 10; ++i) {
    ClPoint c;
    c.cl = Vec3(40 + i, 50, 3);
    c.cc = Vec3(40 + i, 50, 0);
    path.passes[0].push_back(c);
  }
  return path;
}

struct Posted {
  std::vector<ServoCommand> commands;
  size_t count(ServoCommand::Kind kind, int32_t code = 0) const {
    size_t n = 0;
    for (const ServoCommand& c : commands) n += c.kind == kind && (kind != ServoCommand::Kind::User || c.code == code);
    return n;
  }
};

Posture recordAt(const ClPath& path, int32_t k) {
  Posture p;
  p.position = path.passes[0][size_t(k)].cl;
  p.axis = Vec3::UnitZ();
  p.clIndex = k;
  return p;
}

} // namespace

TEST(OperatorEyes, SnapFollowsTheLeadAsksAfterTheReactionAndSkipsAfterGivingUp) {
  const ClPath path = line();
  auto op = std::make_shared<SimOperator>(OperatorEyes::armFor(Mode::Snap, {}, 5));
  Posted posted;
  EyesParams ep;
  ep.mode = Mode::Snap;
  ep.leadSpeed_mm_s = 20;
  ep.giveUp_s = 2;
  std::vector<Vec3> ghost(10, Vec3(0, 0.2, 1).normalized());
  std::vector<uint8_t> ghostValid(10, 1);
  OperatorEyes eyes(ep, OperatorRoute::of(path), ghost, ghostValid, plate().scene, plate().tool, OrientParams{}, op,
                    [&](const ServoCommand& c) { posted.commands.push_back(c); });
  EXPECT_EQ(op->params().pressForce_N, 0.0); // no press outside manual
  EXPECT_EQ(eyes.startAxis(), Vec3::UnitZ());

  ModeStatus ms;
  ms.mode = Mode::Snap;
  ms.index = 3;
  ms.target = path.passes[0][3].cl;
  const double reaction = op->params().reactionDelay_s;
  const Vec3 from = op->intended();
  eyes.look(1.0, ms, eyes.startPosition(), Vec3::UnitZ());
  // Anticipated: the lead's path, from where the hand intends to be, starts a reaction time back
  // and ends at the target.
  EXPECT_EQ(op->target(100.0), ms.target);
  EXPECT_NEAR(op->pathEndTime(), 1.0 - reaction + (ms.target - from).norm() / ep.leadSpeed_mm_s, 1e-9);
  // Red from t = 2: no look before the reaction delay, one after it (the batch ghost: no post).
  ms.colliding = true;
  double t = 2.0;
  for (; t < 2.0 + reaction - 0.01; t += 0.005) eyes.look(t, ms, ms.target, Vec3::UnitZ());
  EXPECT_EQ(eyes.oracleCalls(), 0u);
  eyes.look(2.0 + reaction + 1e-9, ms, ms.target, Vec3::UnitZ());
  EXPECT_EQ(eyes.oracleCalls(), 1u);
  EXPECT_EQ(posted.count(ServoCommand::Kind::User, kModeSetGhost), 0u);
  // Held red past the give-up time: one skip.
  for (t = 2.0 + reaction + 0.005; t <= 2.0 + ep.giveUp_s + 0.05; t += 0.005) eyes.look(t, ms, ms.target, Vec3::UnitZ());
  EXPECT_EQ(posted.count(ServoCommand::Kind::User, kModeSkip), 1u);
  // The first two looks take the batch ghost, later ones ask bestFreeAxis and hand it to the mode.
  // (looks at 0.2 s, 0.5 s + turn + 0.3 s, ...: a third within the 2 s)
  ASSERT_GE(eyes.oracleCalls(), 3u);
  EXPECT_EQ(posted.count(ServoCommand::Kind::User, kModeSetGhost), eyes.oracleCalls() - 2);
  // Paused by the user: no looks, no commands, even while red.
  const size_t calls = eyes.oracleCalls(), commands = posted.commands.size();
  ms.paused = true;
  ms.index = 4;
  ms.target = path.passes[0][4].cl;
  for (double u = t; u < t + 10; u += 0.01) eyes.look(u, ms, ms.target, Vec3::UnitZ());
  EXPECT_EQ(eyes.oracleCalls(), calls);
  EXPECT_EQ(posted.commands.size(), commands);
  EXPECT_EQ(op->target(1e6), ms.target); // the lead is still followed (the mode holds the point)
}

TEST(OperatorEyes, ManualMarksFreeRecordsDoneGoesBackForTheOpenOnesAndEnds) {
  const ClPath path = line();
  auto op = std::make_shared<SimOperator>(OperatorEyes::armFor(Mode::Manual, {}, 2));
  Posted posted;
  EyesParams ep;
  ep.mode = Mode::Manual;
  ep.traceSpeed_mm_s = 5;
  ep.leadSpeed_mm_s = 20;
  OperatorEyes eyes(ep, OperatorRoute::of(path), {}, {}, plate().scene, plate().tool, OrientParams{}, op,
                    [&](const ServoCommand& c) { posted.commands.push_back(c); });
  EXPECT_EQ(eyes.doneTol(), 1.0); // the median step
  EXPECT_NEAR((eyes.startPosition() - (path.passes[0][0].cl + Vec3(0, 0, 0.5))).norm(), 0.0, 1e-12);
  SimPenDevice pen(touchClassSpec());
  pen.setOperator(op);
  pen.open();
  eyes.place(pen);
  EXPECT_EQ(op->target(1e6), path.passes[0][9].cl); // tracing the route

  // Records: 0, 1, 2 free and on their points; 4 with the pen lying flat (the shank in the
  // plate: collides), 6 too far off its point.
  for (int32_t k : {0, 1, 2}) eyes.record(recordAt(path, k));
  Posture flat = recordAt(path, 4);
  flat.axis = Vec3::UnitX();
  ASSERT_TRUE(exactCollides(*plate().scene.part, plate().tool, flat.position, flat.axis));
  eyes.record(flat);
  Posture off = recordAt(path, 6);
  off.position.y() += 1.5;
  eyes.record(off);
  EXPECT_EQ(eyes.doneCount(), 3u);
  EXPECT_TRUE(eyes.done(2));
  EXPECT_FALSE(eyes.done(4));
  EXPECT_FALSE(eyes.done(6));

  // The tool at point 6, free for a reaction time: points 3.. are open behind it, so the hand
  // pauses the mode and goes back to point 3.
  ModeStatus ms;
  ms.mode = Mode::Manual;
  const Vec3 at6 = path.passes[0][6].cl;
  const double reaction = op->params().reactionDelay_s;
  double t = 1.0;
  for (; t < 1.0 + reaction + 0.02 && eyes.returns() == 0; t += 0.005) eyes.look(t, ms, at6, Vec3::UnitZ());
  ASSERT_EQ(eyes.returns(), 1u);
  EXPECT_EQ(posted.count(ServoCommand::Kind::User, kModePause), 1u);
  EXPECT_EQ(op->target(1e6), path.passes[0][3].cl);
  EXPECT_EQ(eyes.furthest(), 6);
  // There (a reaction time after the return move ends), it resumes and traces on from point 3.
  ms.paused = true;
  const double back = op->pathEndTime();
  for (; t < back + reaction + 0.02 && posted.count(ServoCommand::Kind::User, kModeResume) == 0; t += 0.005)
    eyes.look(t, ms, path.passes[0][3].cl, Vec3::UnitZ());
  EXPECT_EQ(posted.count(ServoCommand::Kind::User, kModeResume), 1u);
  EXPECT_EQ(eyes.furthest(), 3);
  EXPECT_EQ(op->target(1e6), path.passes[0][9].cl);
  EXPECT_FALSE(eyes.finished());
  // Every other point recorded free: the session is over at the next look.
  ms.paused = false;
  for (int32_t k = 3; k < 10; ++k) eyes.record(recordAt(path, k));
  EXPECT_EQ(eyes.doneCount(), 10u);
  eyes.look(t, ms, path.passes[0][9].cl, Vec3::UnitZ());
  EXPECT_TRUE(eyes.finished());
}

// Without goBack (the GUI's live hand) the open points are left to the person watching: the
// session ends a reaction time and 0.5 s after the route's end.
TEST(OperatorEyes, ManualWithoutGoingBackEndsAfterTheRoute) {
  const ClPath path = line();
  auto op = std::make_shared<SimOperator>(OperatorEyes::armFor(Mode::Manual, {}, 2));
  Posted posted;
  EyesParams ep;
  ep.mode = Mode::Manual;
  ep.traceSpeed_mm_s = 5;
  ep.goBack = false;
  OperatorEyes eyes(ep, OperatorRoute::of(path), {}, {}, plate().scene, plate().tool, OrientParams{}, op,
                    [&](const ServoCommand& c) { posted.commands.push_back(c); });
  SimPenDevice pen(touchClassSpec());
  pen.setOperator(op);
  pen.open();
  eyes.place(pen);
  const double end = op->pathEndTime() + op->params().reactionDelay_s + 0.5;
  EXPECT_NEAR(op->pathEndTime(), 9.0 / 5, 1e-9);
  ModeStatus ms;
  ms.mode = Mode::Manual;
  for (double t = 0; t < end - 0.01; t += 0.005) eyes.look(t, ms, path.passes[0][std::min(9, int(t * 5))].cl, Vec3::UnitZ());
  EXPECT_FALSE(eyes.finished());
  EXPECT_EQ(eyes.returns(), 0u);
  EXPECT_EQ(posted.commands.size(), 0u);
  eyes.look(end + 0.01, ms, path.passes[0][9].cl, Vec3::UnitZ());
  EXPECT_TRUE(eyes.finished());
}

TEST(OperatorEyes, RefusesAModeWithoutAHandAndAnEmptyRoute) {
  auto op = std::make_shared<SimOperator>();
  EyesParams ep;
  ep.mode = Mode::Auto;
  EXPECT_THROW({ OperatorEyes e(ep, OperatorRoute::of(line()), {}, {}, plate().scene, plate().tool, {}, op, {}); },
               InputError);
  ep.mode = Mode::Snap;
  EXPECT_THROW({ OperatorEyes e(ep, OperatorRoute{}, {}, {}, plate().scene, plate().tool, {}, op, {}); }, InputError);
}
