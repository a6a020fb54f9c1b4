// hapticam collide and hapticam bench collision: the command-line forms, output and errors.
#include "cli/cli_test.h"
#include "model/collision/collision_query.h"
#include "model/geom/shapes.h"
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <map>
#include <cstdio>
#include <set>
#include <sstream>

using namespace hc;
using namespace hc::test;

namespace {

std::string writeFile(const std::string& name, const std::string& text) {
  const std::string path = tmpDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

const char* kTool = "ball:d=6,flute=20,shank=40,holder=30x40,clearance=0.2";

} // namespace

TEST(CliCollide, LinesMatchTheLibrary) {
  // gen:sphere:30 is makeSphere(0, 30, 96, 48).
  const std::string csv = writeFile("collide_ok.csv",
                                    "# x,y,z,i,j,k\n"
                                    "0,0,33,0,0,1\n"
                                    "\n"
                                    "-40,0,20,2,0,0\n" // horizontal shank through the ball: collides
                                    "20,20,40,0.3,0.2,1\n");
  const RunResult r = runHapticam(std::string("collide gen:sphere:30 --tool ") + kTool + " --postures " + csv);
  ASSERT_EQ(r.code, 0) << r.err;
  const PartModelPtr part = PartModel::build(makeSphere(Vec3::Zero(), 30, 96, 48));
  const Tool tool = parseToolSpec(kTool);
  const Vec3 refs[3] = {Vec3(0, 0, 33), Vec3(-40, 0, 20), Vec3(20, 20, 40)};
  const Vec3 axes[3] = {Vec3(0, 0, 1), Vec3(1, 0, 0), Vec3(0.3, 0.2, 1).normalized()};
  std::istringstream in(r.out);
  std::string line;
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(std::getline(in, line)) << r.out;
    int idx = -1, col = -1;
    double clearance = 0, gouge = -1;
    ASSERT_EQ(std::sscanf(line.c_str(), "%d,%d,%lf,%lf", &idx, &col, &clearance, &gouge), 4) << line;
    const ExactResult e = exactQuery(*part, tool, refs[i], axes[i]);
    EXPECT_EQ(idx, i);
    EXPECT_EQ(col, e.collides ? 1 : 0);
    EXPECT_NEAR(clearance, e.clearance, 1e-6 * (1 + std::abs(e.clearance)));
    EXPECT_NEAR(gouge, gougeQuery(*part, tool, refs[i], axes[i]).depth, 1e-6);
  }
  EXPECT_FALSE(std::getline(in, line));
  // Posture 0: the ball rests on the pole, the shank 20 mm above it; posture 1 collides.
  EXPECT_TRUE(r.out.find("\n1,1,") != std::string::npos) << r.out;

  const RunResult j = runHapticam(std::string("collide gen:sphere:30 --tool ") + kTool + " --postures " + csv +
                                  " --mode points --json");
  ASSERT_EQ(j.code, 0) << j.err;
  const auto arr = nlohmann::json::parse(j.out);
  ASSERT_EQ(arr.size(), 3u);
  for (const char* key : {"index", "collides", "clearance", "gouge"}) EXPECT_TRUE(arr[0].contains(key)) << key;
  EXPECT_TRUE(arr[1]["collides"].get<bool>());
  EXPECT_FALSE(arr[0]["collides"].get<bool>());
  EXPECT_NEAR(arr[0]["clearance"].get<double>(), pointsClearance(*part, tool, refs[0], axes[0]), 1e-6);

  // A fixture: the clamp under the second posture's holder is reported through clearance.
  const RunResult f = runHapticam(std::string("collide gen:sphere:30 --tool ") + kTool + " --postures " + csv +
                                  " --fixture gen:clamp");
  ASSERT_EQ(f.code, 0) << f.err;
}

TEST(CliCollide, BadInputExitsTwo) {
  const std::string bad = writeFile("collide_bad.csv", "0,0,33,0,0,1\n# note\n1,2,three,0,0,1\n");
  RunResult r = runHapticam(std::string("collide gen:sphere:30 --tool ") + kTool + " --postures " + bad);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("line 3"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("collide_bad.csv"), std::string::npos) << r.err;
  const std::string zero = writeFile("collide_zero.csv", "0,0,33,0,0,0\n");
  r = runHapticam(std::string("collide gen:sphere:30 --tool ") + kTool + " --postures " + zero);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("line 1"), std::string::npos) << r.err;
  const std::string ok = writeFile("collide_one.csv", "0,0,33,0,0,1\n");
  r = runHapticam("collide gen:sphere:30 --tool ball:d=6,flut=3 --postures " + ok);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("'flut'"), std::string::npos) << r.err;
  r = runHapticam(std::string("collide gen:sphere:30 --tool ") + kTool + " --postures " + ok + " --mode fuzzy");
  EXPECT_EQ(r.code, 2);
  r = runHapticam(std::string("collide /nonexistent/part.stl --tool ") + kTool + " --postures " + ok);
  EXPECT_EQ(r.code, 2);
  r = runHapticam(std::string("collide gen:sphere:30 --tool ") + kTool + " --postures /nonexistent.csv");
  EXPECT_EQ(r.code, 2);
}

TEST(CliBenchCollision, JsonHasEveryQuery) {
  const RunResult r = runHapticam(std::string("bench collision gen:mould:3000 --tool ") + kTool +
                                  " --postures 40 --brute 6 --fcl-distance 4 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["postures"].get<int>(), 40);
  EXPECT_GT(j["triangles"].get<int>(), 2000);
  EXPECT_GT(j["points"].get<int>(), 1000);
  std::set<std::string> names;
  for (const auto& q : j["queries"]) {
    names.insert(q["name"].get<std::string>());
    EXPECT_LE(q["median_us"].get<double>(), q["p99_us"].get<double>());
    EXPECT_LE(q["p99_us"].get<double>(), q["max_us"].get<double>());
    EXPECT_GT(q["n"].get<int>(), 0);
  }
  for (const char* n : {"exact_bool", "exact_distance", "points", "marking", "brute_points", "brute_triangles"})
    EXPECT_TRUE(names.count(n)) << n;
  if (j["fcl_obbrss_build_ms"].get<double>() > 0) { // built with libfcl-dev
    for (const char* n : {"fcl_obbrss_bool", "fcl_obbrss_distance", "fcl_kdop24_bool"}) EXPECT_TRUE(names.count(n)) << n;
    EXPECT_GE(j["agreement"]["exact_vs_fcl_obbrss_bool"].get<double>(), 0.95);
  }
  EXPECT_DOUBLE_EQ(j["agreement"]["exact_vs_brute_triangles"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["agreement"]["points_vs_brute_points"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["agreement"]["exact_bool_vs_exact_distance"].get<double>(), 1.0);
  EXPECT_EQ(runHapticam(std::string("bench collision gen:mould:3000 --tool ") + kTool + " --k 7").code, 2);
}

TEST(CliBenchCollision, ProfileListsTheSlowestMarkings) {
  const RunResult r = runHapticam(std::string("bench collision gen:mould:3000 --tool ") + kTool +
                                  " --postures 300 --brute 0 --no-fcl --profile --tolerance 0.2");
  ASSERT_EQ(r.code, 0) << r.err;
  // The replays alone mark what the bench marked (the marker cleared before each pass).
  std::istringstream in(r.err);
  std::string line;
  int passes = 0, rows = 0;
  bool inTable = false, floor = false;
  while (std::getline(in, line)) {
    size_t again = 0, bench = 0;
    int pass = -1;
    if (std::sscanf(line.c_str(), "marking alone, pass %d: median %*f p99 %*f max %*f us; %zu triangles marked (in the bench %zu)",
                    &pass, &again, &bench) == 3) {
      EXPECT_EQ(pass, passes);
      EXPECT_EQ(again, bench) << line;
      EXPECT_GT(bench, 0u);
      ++passes;
    }
    floor = floor || line.rfind("floor: ", 0) == 0;
    if (line.find("newly") != std::string::npos && line.find("minflt") != std::string::npos) {
      inTable = true;
      continue;
    }
    size_t posture = 0, newly = 0;
    unsigned nodes = 0, tested = 0;
    double us = 0, alone = 0;
    if (inTable && std::sscanf(line.c_str(), "%zu %lf %lf %zu %u %*u %*u %u", &posture, &us, &alone, &newly, &nodes,
                               &tested) == 6) {
      EXPECT_LT(posture, 300u);
      EXPECT_GT(nodes, 0u) << line;
      EXPECT_GT(alone, 0) << line;
      ++rows;
    } else {
      inTable = false; // the table ends at its first other line (the exact and gouge tables follow)
    }
  }
  EXPECT_EQ(passes, 3) << r.err;
  EXPECT_TRUE(floor) << r.err;
  EXPECT_EQ(rows, 5) << r.err; // the slowest 1%, at least 5
}

TEST(CliBenchCollision, ProfileListsTheExactAndGougeTails) {
  const RunResult r = runHapticam(std::string("bench collision gen:mould:3000 --tool ") + kTool +
                                  " --postures 300 --brute 0 --no-fcl --profile");
  ASSERT_EQ(r.code, 0) << r.err;
  std::istringstream in(r.err);
  std::string line, kind;
  std::map<std::string, int> rows, bestOf3;
  while (std::getline(in, line)) {
    char name[32] = {};
    double median = 0, p99 = 0, max = 0;
    if (std::sscanf(line.c_str(), "%31s best of 3 per posture: median %lf p99 %lf max %lf", name, &median, &p99, &max) ==
        4) {
      EXPECT_LE(median, p99) << line;
      EXPECT_LE(p99, max) << line;
      EXPECT_NE(line.find("floor"), std::string::npos) << line;
      ++bestOf3[name];
      continue;
    }
    if (std::sscanf(line.c_str(), "%31s profile: median over all postures:", name) == 1 &&
        line.find(" triangles; minor faults") != std::string::npos) {
      kind = name;
      continue;
    }
    if (line.find("rerun_min") != std::string::npos) continue; // the table's header
    size_t posture = 0;
    double us = 0, rerun = 0;
    long faults = 0, rerunFaults = 0;
    unsigned nodes = 0, tris = 0;
    if (!kind.empty() && std::sscanf(line.c_str(), "%zu %lf %lf %ld %ld %u %u", &posture, &us, &rerun, &faults,
                                     &rerunFaults, &nodes, &tris) == 7) {
      EXPECT_LT(posture, 300u) << line;
      EXPECT_GT(rerun, 0) << line;
      EXPECT_GT(nodes, 0u) << line; // every query bounds the root at least
      ++rows[kind];
    } else {
      kind.clear();
    }
  }
  for (const char* k : {"exact_bool", "exact_distance", "gouge"}) {
    EXPECT_EQ(bestOf3[k], 1) << k << "\n" << r.err;
    EXPECT_EQ(rows[k], 5) << k << "\n" << r.err; // 1% of 300, at least 5
  }
}

TEST(CliBenchCollision, SeedAndScale) {
  const std::string base = std::string("bench collision gen:mould:3000 --tool ") + kTool + " --postures 200 --brute 0 --no-fcl --json";
  auto collisions = [&](const std::string& extra) {
    const RunResult r = runHapticam(base + extra);
    EXPECT_EQ(r.code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    return j["exact_collisions"].get<long>() * 100000 + j["marked_triangles"].get<long>();
  };
  // The default seed is the one the bench always used; another seed draws other postures.
  EXPECT_EQ(collisions(""), collisions(" --seed 20261215"));
  EXPECT_NE(collisions(""), collisions(" --seed 1"));
  const RunResult neg = runHapticam(base + " --seed -1");
  EXPECT_EQ(neg.code, 2);
  EXPECT_NE(neg.err.find("--seed"), std::string::npos) << neg.err;
  // --scale converts a part file's units; a generated part has none to convert.
  const RunResult gen = runHapticam(base + " --scale 25.4");
  EXPECT_EQ(gen.code, 2);
  EXPECT_NE(gen.err.find("--scale"), std::string::npos) << gen.err;
  const RunResult zero = runHapticam(base + " --scale 0");
  EXPECT_EQ(zero.code, 2);
  EXPECT_NE(zero.err.find("--scale"), std::string::npos) << zero.err;
  // The inch mould cavity at its size in mm: the tool meets it differently than at 4 mm wide.
  const std::string cav = std::string("bench collision ") + dataPart("ocl_ktoolcav.stl") + " --tool " + kTool +
                          " --postures 200 --brute 0 --no-fcl --json";
  const RunResult inch = runHapticam(cav), mm = runHapticam(cav + " --scale 25.4");
  ASSERT_EQ(inch.code, 0) << inch.err;
  ASSERT_EQ(mm.code, 0) << mm.err;
  const auto ji = nlohmann::json::parse(inch.out), jm = nlohmann::json::parse(mm.out);
  EXPECT_EQ(ji["triangles"], jm["triangles"]);
  EXPECT_NE(ji["exact_collisions"], jm["exact_collisions"]);
}
