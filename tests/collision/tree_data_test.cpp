// k-DOP trees exported as flat arrays and rebuilt without recomputation: identical answers to
// the built trees, and corrupt arrays refused with a clear error. Normal slabs hold their
// triangles (checked against every vertex, brute force).
#include "brute_force.h"
#include "model/collision/collision_query.h"
#include "model/collision/triangle_marker.h"
#include "model/core/error.h"
#include "model/geom/shapes.h"
#include <gtest/gtest.h>
#include <cmath>
#include <functional>
#include <iomanip>

using namespace hc;
using namespace hc::test;

namespace {

const Tool& tool() {
  static const Tool t = parseToolSpec("ball:d=6,flute=20,shank=40,holder=30x40,clearance=0.2");
  return t;
}

void expectSameAnswers(const PartModelPtr& a, const PartModelPtr& b, int n, unsigned seed) {
  const auto postures = randomPostures(a->mesh(), n, 3.0, 60, seed);
  TriangleMarker ma(a), mb(b);
  std::vector<uint32_t> na, nb;
  PointsResult pa, pb;
  PointsRequest all;
  all.want = PointsRequest::Want::All;
  ExactRequest boolOnly;
  boolOnly.wantDistance = false;
  for (size_t i = 0; i < postures.size(); ++i) {
    const auto& p = postures[i];
    const ExactResult ea = exactQuery(*a, tool(), p.ref, p.axis), eb = exactQuery(*b, tool(), p.ref, p.axis);
    ASSERT_EQ(ea.clearance, eb.clearance) << "posture " << i;
    EXPECT_EQ(ea.triangle, eb.triangle) << "posture " << i;
    EXPECT_EQ(exactQuery(*a, tool(), p.ref, p.axis, boolOnly).collides,
              exactQuery(*b, tool(), p.ref, p.axis, boolOnly).collides);
    pointsQuery(*a, tool(), p.ref, p.axis, all, pa);
    pointsQuery(*b, tool(), p.ref, p.axis, all, pb);
    EXPECT_EQ(pa.points, pb.points) << "posture " << i;
    EXPECT_EQ(gougeQuery(*a, tool(), p.ref, p.axis).depth, gougeQuery(*b, tool(), p.ref, p.axis).depth);
    EXPECT_EQ(ma.mark(tool(), p.ref, p.axis, 0.05, na), mb.mark(tool(), p.ref, p.axis, 0.05, nb));
    std::sort(na.begin(), na.end());
    std::sort(nb.begin(), nb.end());
    EXPECT_EQ(na, nb) << "posture " << i;
  }
  EXPECT_EQ(ma.markedCount(), mb.markedCount());
}

TEST(TreeData, RoundTripGivesIdenticalAnswers) {
  for (int k : {6, 26}) {
    SCOPED_TRACE("k = " + std::to_string(k));
    PartModelOptions opt;
    opt.k = k;
    const PartModelPtr built = PartModel::build(makeMouldSurface(20000), opt);
    const PartModelPtr loaded = PartModel::fromTrees(built->mesh(), built->exportTrees());
    EXPECT_EQ(loaded->triangleTree().depth(), built->triangleTree().depth());
    EXPECT_EQ(loaded->pointTree().nodes().size(), built->pointTree().nodes().size());
    EXPECT_EQ(loaded->triangleTree().memoryBytes(), built->triangleTree().memoryBytes());
    expectSameAnswers(built, loaded, 150, 11u + unsigned(k));
  }
}

TEST(TreeData, RoundTripWithoutPointTree) {
  PartModelOptions opt;
  opt.buildPointTree = false;
  const PartModelPtr built = PartModel::build(makeImpeller(), opt);
  const PartModelPtr loaded = PartModel::fromTrees(built->mesh(), built->exportTrees());
  EXPECT_TRUE(loaded->pointTree().empty());
  const auto postures = randomPostures(built->mesh(), 60, 3.0, 60, 5);
  for (const auto& p : postures)
    ASSERT_EQ(exactQuery(*built, tool(), p.ref, p.axis).clearance, exactQuery(*loaded, tool(), p.ref, p.axis).clearance);
}

// Each corruption of the arrays gives an InputError naming the problem, never a crash.
TEST(TreeData, CorruptArraysAreRefused) {
  const PartModelPtr built = PartModel::build(makeMouldSurface(2000));
  const PartModelTrees good = built->exportTrees();
  const size_t nn = good.triangles.nodes.size() / 2;
  ASSERT_GT(nn, 8u);
  uint32_t inner = 0; // an inner node and a leaf
  while (good.triangles.nodes[2 * inner + 1] != 0) ++inner;
  uint32_t leaf = 0;
  while (good.triangles.nodes[2 * leaf + 1] == 0) ++leaf;
  const std::vector<std::pair<std::string, std::function<void(PartModelTrees&)>>> cases = {
      {"version", [](PartModelTrees& t) { t.version = 99; }},
      {"tree version", [](PartModelTrees& t) { t.triangles.version = 7; }},
      {"k", [](PartModelTrees& t) { t.triangles.k = 8; }},
      {"slab count", [](PartModelTrees& t) { t.triangles.slabs.pop_back(); }},
      {"node count", [](PartModelTrees& t) { t.triangles.nodes.pop_back(); }},
      {"prim count", [](PartModelTrees& t) { t.triangles.prims.pop_back(); }},
      {"normal slab count", [](PartModelTrees& t) { t.triangles.normalSlabs.clear(); }},
      {"prim out of range", [](PartModelTrees& t) { t.triangles.prims[3] = 1u << 30; }},
      {"prim twice", [](PartModelTrees& t) { t.triangles.prims[3] = t.triangles.prims[4]; }},
      {"child out of range", [&](PartModelTrees& t) { t.triangles.nodes[2 * inner] = uint32_t(nn); }},
      {"child before parent", [&](PartModelTrees& t) { t.triangles.nodes[2 * inner] = 0; }},
      {"leaf range", [&](PartModelTrees& t) { t.triangles.nodes[2 * leaf] = 1u << 31; }},
      {"nan slab", [](PartModelTrees& t) { t.triangles.slabs[5] = std::nanf(""); }},
      {"empty slab", [](PartModelTrees& t) { std::swap(t.triangles.slabs[0], t.triangles.slabs[1]); t.triangles.slabs[0] += 1; }},
      {"inf normal", [](PartModelTrees& t) { t.triangles.normalSlabs[0] = INFINITY; }},
      {"zero normal", [](PartModelTrees& t) { t.triangles.normalSlabs[0] = t.triangles.normalSlabs[1] = t.triangles.normalSlabs[2] = 0; }},
      {"point prim", [](PartModelTrees& t) { t.points.prims[0] = t.points.prims[1]; }},
      {"point normal slabs", [](PartModelTrees& t) { t.points.normalSlabs.assign(t.points.nodes.size() / 2 * 5, 1.0f); }},
  };
  for (const auto& [name, corrupt] : cases) {
    SCOPED_TRACE(name);
    PartModelTrees t = good;
    corrupt(t);
    EXPECT_THROW(PartModel::fromTrees(built->mesh(), std::move(t), "blob"), InputError);
  }
  // Trees of another mesh with other counts.
  EXPECT_THROW(PartModel::fromTrees(makeMouldSurface(4000), good, "blob"), InputError);
  try {
    PartModelTrees t = good;
    t.triangles.prims[3] = 1u << 30;
    PartModel::fromTrees(built->mesh(), std::move(t), "blob.hcproj");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("blob.hcproj"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("out of range"), std::string::npos) << e.what();
  }
}

// Every vertex of every triangle under a node lies within the node's normal slab (the bound
// the distance search relies on), for a curved closed part and a wavy surface.
TEST(TreeData, NormalSlabsHoldTheirTriangles) {
  for (const TriMesh& mesh : {makeImpeller(), makeMouldSurface(5000)}) {
    const PartModelPtr part = PartModel::build(mesh);
    const KdopTree& tree = part->triangleTree();
    const auto& nodes = tree.nodes();
    // Parent of each node, to walk up from the leaves.
    std::vector<int64_t> parent(nodes.size(), -1);
    for (size_t i = 0; i < nodes.size(); ++i)
      if (nodes[i].count == 0) parent[nodes[i].first] = parent[nodes[i].first + 1] = int64_t(i);
    size_t checked = 0;
    for (size_t leaf = 0; leaf < nodes.size(); ++leaf) {
      if (nodes[leaf].count == 0) continue;
      for (uint32_t j = nodes[leaf].first; j < nodes[leaf].first + nodes[leaf].count; ++j)
        for (uint32_t v : mesh.triangles[tree.primIndices()[j]])
          for (int64_t n = int64_t(leaf); n >= 0; n = parent[size_t(n)]) {
            const float* s = tree.normalSlab(uint32_t(n));
            const double d = double(s[0]) * mesh.vertices[v].x() + double(s[1]) * mesh.vertices[v].y() +
                             double(s[2]) * mesh.vertices[v].z();
            ASSERT_GE(d, double(s[3])) << "node " << n << " leaf " << leaf << " d " << std::setprecision(17) << d;
            ASSERT_LE(d, double(s[4])) << "node " << n << " leaf " << leaf << " d " << std::setprecision(17) << d << " hi " << s[4];
            ++checked;
          }
    }
    EXPECT_GT(checked, mesh.triangles.size() * 3);
  }
}

} // namespace

namespace {

// Trees of more than KdopTree::kParallelBuild primitives are built as two halves on two
// threads: the merged layout passes the structural checks of fromData and the points query
// agrees with brute force over every mesh point.
TEST(TreeData, ParallelBuildIsAValidTree) {
  const TriMesh mesh = makeMouldSurface(300000);
  ASSERT_GT(mesh.vertices.size(), KdopTree::kParallelBuild);
  const PartModelPtr part = PartModel::build(mesh);
  EXPECT_NO_THROW(KdopTree::fromData(part->triangleTree().exportData(), mesh.triangles.size(), true, "t"));
  EXPECT_NO_THROW(KdopTree::fromData(part->pointTree().exportData(), mesh.vertices.size(), false, "p"));
  const auto postures = randomPostures(mesh, 40, 3.0, 60, 9);
  int hits = 0;
  PointsResult r;
  for (size_t i = 0; i < postures.size(); ++i) {
    const auto& p = postures[i];
    pointsQuery(*part, tool(), p.ref, p.axis, PointsRequest{}, r);
    const bool brute = brutePointsCollide(mesh, tool(), p.ref, p.axis);
    EXPECT_EQ(r.collides, brute) << "posture " << i;
    hits += brute;
  }
  // Tools sunk 30 mm along the axis: the shank meets the surface.
  for (size_t i = 0; i < 8; ++i) {
    const Vec3 ref = postures[i].ref - 30 * postures[i].axis;
    pointsQuery(*part, tool(), ref, postures[i].axis, PointsRequest{}, r);
    const bool brute = brutePointsCollide(mesh, tool(), ref, postures[i].axis);
    EXPECT_EQ(r.collides, brute) << "sunk posture " << i;
    hits += brute;
  }
  EXPECT_GT(hits, 0);
}

} // namespace
