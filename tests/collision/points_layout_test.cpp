// The point query's layout of the point tree (collision_internal.h: sibling boxes in one record,
// points in leaf order) and its node test (the (h, rho) box bound, the deeper-child order and
// the whole-node accept), against brute force over the points.
#include "brute_force.h"
#include "model/collision/collision_internal.h"
#include "model/collision/collision_query.h"
#include "model/geom/shapes.h"
#include <gtest/gtest.h>

using namespace hc;
using namespace hc::test;

namespace {

// Walks the layout: every point once, each leaf's points inside its box, leaves no larger than
// kLeafPoints unless a tree leaf was (at most KdopTree::kLeafSize).
void checkLayout(const PartModel& part) {
  const detail::PointLayout& L = part.pointLayout();
  const auto& verts = part.mesh().vertices;
  ASSERT_EQ(L.points.size(), verts.size());
  ASSERT_EQ(L.index.size(), verts.size());
  std::vector<int> seen(verts.size(), 0);
  for (size_t j = 0; j < L.index.size(); ++j) {
    ASSERT_LT(L.index[j], verts.size());
    ++seen[L.index[j]];
    EXPECT_EQ(L.points[j], verts[L.index[j]]);
  }
  for (int s : seen) ASSERT_EQ(s, 1);
  struct Item {
    uint32_t link, count;
    float lo[3], hi[3];
  };
  std::vector<Item> stack;
  Item root{L.rootLink, L.rootCount, {}, {}};
  for (int a = 0; a < 3; ++a) {
    root.lo[a] = L.rootLo[a];
    root.hi[a] = L.rootHi[a];
  }
  stack.push_back(root);
  size_t leafPoints = 0;
  while (!stack.empty()) {
    const Item it = stack.back();
    stack.pop_back();
    if (it.count != 0) {
      EXPECT_LE(it.count, std::max<uint32_t>(detail::PointLayout::kLeafPoints, KdopTree::kLeafSize));
      for (uint32_t j = it.link; j < it.link + it.count; ++j) {
        ASSERT_LT(j, L.points.size());
        for (int a = 0; a < 3; ++a) {
          EXPECT_LE(double(it.lo[a]), L.points[j][a]);
          EXPECT_GE(double(it.hi[a]), L.points[j][a]);
        }
      }
      leafPoints += it.count;
      continue;
    }
    ASSERT_LT(it.link, L.pairs.size());
    const detail::PointLayout::Pair& pr = L.pairs[it.link];
    for (int c = 0; c < 2; ++c) {
      Item ch{pr.link[c], pr.count[c], {}, {}};
      for (int a = 0; a < 3; ++a) {
        ch.lo[a] = pr.lo[c][a];
        ch.hi[a] = pr.hi[c][a];
        EXPECT_LE(it.lo[a], ch.lo[a]); // a child's box within its parent's
        EXPECT_GE(it.hi[a], ch.hi[a]);
      }
      stack.push_back(ch);
    }
  }
  EXPECT_EQ(leafPoints, verts.size());
}

std::vector<uint32_t> bruteInside(const TriMesh& mesh, const Tool& tool, const Vec3& ref, const Vec3& axis) {
  std::vector<uint32_t> out;
  const auto body = refBody(tool, ref, axis);
  for (size_t v = 0; v < mesh.vertices.size(); ++v) {
    bool in = false;
    for (const RefCylinder& c : body) in = in || refCylinderSdf(c, mesh.vertices[v]) < 0;
    if (in) out.push_back(uint32_t(v));
  }
  return out;
}

} // namespace

TEST(PointsLayout, HoldsEveryPointOnceInsideItsBoxes) {
  for (const TriMesh& mesh : {makeMouldSurface(20000, 60), makeImpeller(), makeSphere(Vec3(1, 2, 3), 10, 24, 12)}) {
    const PartModelPtr part = PartModel::build(mesh);
    checkLayout(*part);
    // The same layout from stored trees.
    const PartModelPtr again = PartModel::fromTrees(mesh, part->exportTrees());
    checkLayout(*again);
    EXPECT_EQ(again->pointLayout().index, part->pointLayout().index);
  }
}

// Deep, shallow and near-miss postures of a tool with stacked holders over a dense mould: Any,
// First and All against brute force over every point. Deep ones accept whole nodes (more points
// reported than tested), which must still list exactly the points inside.
TEST(PointsLayout, DeepAndNearPosturesAgreeWithBruteForce) {
  const TriMesh mesh = makeMouldSurface(30000, 60);
  const PartModelPtr part = PartModel::build(mesh);
  const Tool tool = parseToolSpec("ball:d=6,flute=10,shank=8,holder=16x6,holder=30x20,clearance=0.2");
  int hits = 0, misses = 0, wholeAccepts = 0;
  PointsResult any, first, all;
  for (double offset : {-14.0, -6.0, -1.0, 3.0, 6.0}) {
    const auto postures = randomPostures(mesh, 40, offset, 85, 17 + unsigned(offset + 20));
    for (size_t i = 0; i < postures.size(); ++i) {
      const auto& p = postures[i];
      const std::vector<uint32_t> inside = bruteInside(mesh, tool, p.ref, p.axis);
      pointsQuery(*part, tool, p.ref, p.axis, PointsRequest{PointsRequest::Want::Any}, any);
      pointsQuery(*part, tool, p.ref, p.axis, PointsRequest{PointsRequest::Want::First}, first);
      pointsQuery(*part, tool, p.ref, p.axis, PointsRequest{PointsRequest::Want::All}, all);
      EXPECT_EQ(any.collides, !inside.empty()) << "offset " << offset << " posture " << i;
      EXPECT_EQ(first.collides, !inside.empty()) << "offset " << offset << " posture " << i;
      std::vector<uint32_t> got = all.points;
      std::sort(got.begin(), got.end());
      EXPECT_EQ(got, inside) << "offset " << offset << " posture " << i;
      if (first.collides) {
        EXPECT_TRUE(std::binary_search(inside.begin(), inside.end(), uint32_t(first.firstPoint)));
      }
      wholeAccepts += all.points.size() > all.pointsTested;
      hits += !inside.empty();
      misses += inside.empty();
    }
  }
  EXPECT_GT(hits, 40);
  EXPECT_GT(misses, 40);
  EXPECT_GT(wholeAccepts, 5);
}
