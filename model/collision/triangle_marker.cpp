#include "model/collision/triangle_marker.h"
#include "model/collision/collision_internal.h"
#include "model/core/error.h"
#include <algorithm>
#include <cmath>

namespace hc {

namespace {

// The contiguous range of primIndices() under node n (a top-down build keeps each subtree's
// primitives together): the leftmost leaf's first to the rightmost leaf's end.
void subtreeRange(const KdopTree& tree, uint32_t n, uint32_t& begin, uint32_t& end) {
  const auto& nodes = tree.nodes();
  uint32_t l = n, r = n;
  while (nodes[l].count == 0) l = nodes[l].first;
  while (nodes[r].count == 0) r = nodes[r].first + 1;
  begin = nodes[l].first;
  end = nodes[r].first + nodes[r].count;
}

// Calls inRange(begin, end) for runs of primIndices() wholly within reach and inOne(t) for
// single triangles within reach.
template <class InRange, class InOne>
void visitWithin(const PartModel& part, const Tool& tool, const Vec3& ref, const Vec3& axis, double tolerance,
                 InRange&& inRange, InOne&& inOne) {
  const KdopTree& tree = part.triangleTree();
  if (tree.empty()) return;
  const detail::CutterCore cc = detail::cutterCore(tool, ref, axis);
  detail::FrustumCtx c;
  detail::makeCtx(c, cc.core, tree.k());
  const double threshold = cc.dilation + tolerance;
  const bool segmentCore = cc.core.r0 == 0 && cc.core.r1 == 0;
  const auto& nodes = tree.nodes();
  const auto& prims = tree.primIndices();
  const TriMesh& mesh = part.mesh();
  uint32_t stack[128];
  int sp = 0;
  stack[sp++] = 0;
  while (sp > 0) {
    const uint32_t n = stack[--sp];
    if (detail::nodeBound(tree, n, c, std::nextafter(threshold, kInf)) > threshold) continue;
    const float* s = tree.slabs(n);
    const Vec3 centre(0.5 * (double(s[0]) + s[1]), 0.5 * (double(s[2]) + s[3]), 0.5 * (double(s[4]) + s[5]));
    const Vec3 half(0.5 * (double(s[1]) - s[0]), 0.5 * (double(s[3]) - s[2]), 0.5 * (double(s[5]) - s[4]));
    // The sdf is 1-Lipschitz: every point of the box is within sdf(centre) + |half| of the body.
    if (geom::frustumSdf(c.f, centre) + half.norm() <= threshold) {
      uint32_t b, e;
      subtreeRange(tree, n, b, e);
      inRange(b, e);
      continue;
    }
    const KdopTree::Node& nd = nodes[n];
    if (nd.count == 0) {
      stack[sp++] = nd.first + 1;
      stack[sp++] = nd.first;
      continue;
    }
    for (uint32_t j = nd.first; j < nd.first + nd.count; ++j) {
      const uint32_t t = prims[j];
      const Vec3& v0 = mesh.corner(t, 0);
      const Vec3& v1 = mesh.corner(t, 1);
      const Vec3& v2 = mesh.corner(t, 2);
      if (detail::triangleLowerBound(c, v0, v1, v2) > threshold) continue;
      const double tight = detail::triangleLowerBoundTight(c, v0, v1, v2);
      if (tight > threshold) continue;
      if (segmentCore) { // ball: the core is the axis segment, its distance is exact
        if (geom::segmentTriangleDistance(c.f.c0, c.top, v0, v1, v2) <= threshold) inOne(t);
        continue;
      }
      if (geom::frustumSdf(c.f, v0) <= threshold || geom::frustumSdf(c.f, v1) <= threshold ||
          geom::frustumSdf(c.f, v2) <= threshold ||
          geom::triangleSdf(c.f, v0, v1, v2, threshold, false).value <= threshold)
        inOne(t);
    }
  }
}

} // namespace

void trianglesWithinCutter(const PartModel& part, const Tool& tool, const Vec3& ref, const Vec3& axis,
                           double tolerance, std::vector<uint32_t>& out) {
  const auto& prims = part.triangleTree().primIndices();
  visitWithin(
      part, tool, ref, axis, tolerance,
      [&](uint32_t b, uint32_t e) { out.insert(out.end(), prims.begin() + b, prims.begin() + e); },
      [&](uint32_t t) { out.push_back(t); });
}

TriangleMarker::TriangleMarker(PartModelPtr part) : m_part(std::move(part)) {
  HC_ASSERT(m_part != nullptr, "TriangleMarker needs a part");
  m_marked.assign(m_part->mesh().triangleCount(), 0);
}

size_t TriangleMarker::mark(const Tool& tool, const Vec3& ref, const Vec3& axis, double tolerance,
                            std::vector<uint32_t>& newly) {
  newly.clear();
  const auto& prims = m_part->triangleTree().primIndices();
  auto one = [&](uint32_t t) {
    if (m_marked[t]) return;
    m_marked[t] = 1;
    newly.push_back(t);
  };
  visitWithin(
      *m_part, tool, ref, axis, tolerance,
      [&](uint32_t b, uint32_t e) {
        for (uint32_t j = b; j < e; ++j) one(prims[j]);
      },
      one);
  m_count += newly.size();
  return newly.size();
}

bool TriangleMarker::setMarked(uint32_t triangle) {
  HC_ASSERT(triangle < m_marked.size(), "triangle index out of range");
  if (m_marked[triangle]) return false;
  m_marked[triangle] = 1;
  ++m_count;
  return true;
}

void TriangleMarker::clear() {
  std::fill(m_marked.begin(), m_marked.end(), uint8_t(0));
  m_count = 0;
}

} // namespace hc
