#include "model/collision/kdop_tree.h"
#include "model/core/error.h"
#include <cmath>
#include <thread>

namespace hc {

namespace {

std::vector<Vec3> makeDirections(int k) {
  std::vector<Vec3> d = {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
  if (k >= 14) {
    for (const Vec3& v : {Vec3(1, 1, 1), Vec3(1, -1, 1), Vec3(1, 1, -1), Vec3(1, -1, -1)})
      d.push_back(v.normalized());
  }
  if (k >= 18) {
    for (const Vec3& v : {Vec3(1, 1, 0), Vec3(1, 0, 1), Vec3(0, 1, 1), Vec3(1, -1, 0), Vec3(1, 0, -1),
                          Vec3(0, 1, -1)})
      d.push_back(v.normalized());
  }
  if (k == 18) d.erase(d.begin() + 3, d.begin() + 7); // 18-DOP: axes + edge diagonals only
  return d;
}

float roundDown(double v) {
  float f = float(v);
  if (double(f) > v) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
  return f;
}
float roundUp(double v) {
  float f = float(v);
  if (double(f) < v) f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}

struct Item {
  float c[3];
  uint32_t index;
};

} // namespace

const std::vector<Vec3>& KdopTree::directions(int k) {
  static const std::vector<Vec3> d6 = makeDirections(6), d14 = makeDirections(14),
                                  d18 = makeDirections(18), d26 = makeDirections(26);
  switch (k) {
  case 6: return d6;
  case 14: return d14;
  case 18: return d18;
  case 26: return d26;
  default: throw InputError("k-DOP", "k must be 6, 14, 18 or 26, not " + std::to_string(k));
  }
}

template <class SlabOfPrim>
void KdopTree::build(std::vector<Vec3>& centroids, int k, SlabOfPrim&& slabOfPrim) {
  const std::vector<Vec3>& dirs = directions(k);
  m_k = k;
  m_depth = 0;
  m_nodes.clear();
  m_slabs.clear();
  m_prims.clear();
  const size_t n = centroids.size();
  if (n == 0) return;
  HC_ASSERT(n < (size_t(1) << 31), "too many primitives for a k-DOP tree");

  std::vector<Item> items(n);
  for (size_t i = 0; i < n; ++i)
    items[i] = Item{{float(centroids[i].x()), float(centroids[i].y()), float(centroids[i].z())}, uint32_t(i)};

  // Top-down median split on the longest axis of the centroid box: O(n log n) in all.
  struct Range {
    uint32_t node, begin, end, depth;
  };
  m_nodes.reserve(2 * (n / kLeafSize + 1));
  m_nodes.push_back(Node{});
  // Splits one range into two child ranges (or makes a leaf); returns false for a leaf.
  auto split = [&](const Range& r, std::vector<Node>& nodes, Range& left, Range& right) {
    const uint32_t count = r.end - r.begin;
    if (count <= kLeafSize) {
      nodes[r.node] = Node{r.begin, count};
      return false;
    }
    float lo[3] = {items[r.begin].c[0], items[r.begin].c[1], items[r.begin].c[2]};
    float hi[3] = {lo[0], lo[1], lo[2]};
    for (uint32_t i = r.begin + 1; i < r.end; ++i)
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], items[i].c[a]);
        hi[a] = std::max(hi[a], items[i].c[a]);
      }
    int axis = 0;
    for (int a = 1; a < 3; ++a)
      if (hi[a] - lo[a] > hi[axis] - lo[axis]) axis = a;
    const uint32_t mid = r.begin + count / 2;
    std::nth_element(items.begin() + r.begin, items.begin() + mid, items.begin() + r.end,
                     [axis](const Item& a, const Item& b) { return a.c[axis] < b.c[axis]; });
    const uint32_t l = uint32_t(nodes.size());
    nodes.push_back(Node{});
    nodes.push_back(Node{});
    nodes[r.node] = Node{l, 0};
    left = Range{l, r.begin, mid, r.depth + 1};
    right = Range{l + 1, mid, r.end, r.depth + 1};
    return true;
  };

  // Splits every range under r into `nodes` (r.node indexes nodes); returns the depth reached.
  auto splitAll = [&](Range r0, std::vector<Node>& nodes) {
    int depth = 0;
    std::vector<Range> stack;
    stack.push_back(r0);
    while (!stack.empty()) {
      const Range r = stack.back();
      stack.pop_back();
      depth = std::max(depth, int(r.depth));
      Range a, b;
      if (split(r, nodes, a, b)) {
        stack.push_back(b);
        stack.push_back(a);
      }
    }
    return depth;
  };
  Range left, right;
  if (n < kParallelBuild || !split(Range{0, 0, uint32_t(n), 1}, m_nodes, left, right)) {
    m_nodes.resize(1);
    m_depth = splitAll(Range{0, 0, uint32_t(n), 1}, m_nodes);
  } else {
    // The two halves on two threads (disjoint item ranges), each into its own node array with
    // its root at 0, then laid out after the root pair: [root, left, right, left's, right's].
    std::vector<Node> na(1), nb(1);
    na.reserve(2 * ((left.end - left.begin) / kLeafSize + 1));
    nb.reserve(2 * ((right.end - right.begin) / kLeafSize + 1));
    int da = 0, db = 0;
    std::thread t([&] { da = splitAll(Range{0, left.begin, left.end, 2}, na); });
    db = splitAll(Range{0, right.begin, right.end, 2}, nb);
    t.join();
    m_depth = std::max(da, db);
    const uint32_t offA = 2, offB = 2 + uint32_t(na.size() - 1);
    m_nodes.resize(1 + na.size() + nb.size());
    m_nodes[0] = Node{1, 0};
    auto place = [&](const std::vector<Node>& src, uint32_t at, uint32_t off) {
      for (size_t i = 0; i < src.size(); ++i) {
        Node nd = src[i];
        if (nd.count == 0) nd.first = nd.first + off;
        m_nodes[i == 0 ? at : i + off] = nd;
      }
    };
    place(na, 1, offA);
    place(nb, 2, offB);
  }
  m_prims.resize(n);
  for (size_t i = 0; i < n; ++i) m_prims[i] = items[i].index;
  std::vector<Item>().swap(items);

  // Slabs bottom-up: children always have larger indices than their parent.
  const int h = k / 2;
  m_slabs.assign(m_nodes.size() * size_t(k), 0.0f);
  auto leafSlabs = [&](size_t begin, size_t end) {
    double ext[26];
    for (size_t ni = begin; ni < end; ++ni) {
      const Node& nd = m_nodes[ni];
      if (nd.count == 0) continue;
      for (int i = 0; i < h; ++i) {
        ext[2 * i] = kInf;
        ext[2 * i + 1] = -kInf;
      }
      for (uint32_t j = nd.first; j < nd.first + nd.count; ++j) slabOfPrim(m_prims[j], dirs, ext);
      float* s = &m_slabs[ni * size_t(k)];
      for (int i = 0; i < h; ++i) {
        s[2 * i] = roundDown(ext[2 * i]);
        s[2 * i + 1] = roundUp(ext[2 * i + 1]);
      }
    }
  };
  const size_t nn = m_nodes.size();
  if (nn > 200000) {
    std::thread t([&] { leafSlabs(0, nn / 2); });
    leafSlabs(nn / 2, nn);
    t.join();
  } else {
    leafSlabs(0, nn);
  }
  for (size_t ni = nn; ni-- > 0;) {
    const Node& nd = m_nodes[ni];
    if (nd.count != 0) continue;
    float* s = &m_slabs[ni * size_t(k)];
    const float* a = &m_slabs[size_t(nd.first) * size_t(k)];
    const float* b = a + k;
    for (int i = 0; i < h; ++i) {
      s[2 * i] = std::min(a[2 * i], b[2 * i]);
      s[2 * i + 1] = std::max(a[2 * i + 1], b[2 * i + 1]);
    }
  }
}

void KdopTree::buildPoints(const std::vector<Vec3>& points, int k) {
  m_normalSlabs.clear();
  std::vector<Vec3> c = points;
  build(c, k, [&](uint32_t p, const std::vector<Vec3>& dirs, double* ext) {
    const Vec3& v = points[p];
    for (size_t i = 0; i < dirs.size(); ++i) {
      const double d = dirs[i].dot(v);
      ext[2 * i] = std::min(ext[2 * i], d);
      ext[2 * i + 1] = std::max(ext[2 * i + 1], d);
    }
  });
}

void KdopTree::buildTriangles(const std::vector<Vec3>& vertices, const std::vector<std::array<uint32_t, 3>>& tris,
                              int k) {
  std::vector<Vec3> c(tris.size());
  for (size_t i = 0; i < tris.size(); ++i)
    c[i] = (vertices[tris[i][0]] + vertices[tris[i][1]] + vertices[tris[i][2]]) / 3.0;
  build(c, k, [&](uint32_t t, const std::vector<Vec3>& dirs, double* ext) {
    for (int corner = 0; corner < 3; ++corner) {
      const Vec3& v = vertices[tris[t][corner]];
      for (size_t i = 0; i < dirs.size(); ++i) {
        const double d = dirs[i].dot(v);
        ext[2 * i] = std::min(ext[2 * i], d);
        ext[2 * i + 1] = std::max(ext[2 * i + 1], d);
      }
    }
  });
  buildNormalSlabs(vertices, tris);
}

namespace {
// Outward rounding with a margin for the double arithmetic before it.
float slabLo(double v) { return roundDown(v - 1e-12 * (1.0 + std::abs(v))); }
float slabHi(double v) { return roundUp(v + 1e-12 * (1.0 + std::abs(v))); }
} // namespace

void KdopTree::buildNormalSlabs(const std::vector<Vec3>& vertices, const std::vector<std::array<uint32_t, 3>>& tris) {
  const size_t nn = m_nodes.size();
  m_normalSlabs.assign(nn * kNormalSlab, 0.0f);
  std::vector<Vec3> areaNormal(nn, Vec3::Zero());
  // Children always have larger indices than their parent: one backward pass.
  for (size_t ni = nn; ni-- > 0;) {
    const Node& nd = m_nodes[ni];
    float* out = &m_normalSlabs[ni * kNormalSlab];
    Vec3 sum = Vec3::Zero();
    if (nd.count != 0) {
      for (uint32_t j = nd.first; j < nd.first + nd.count; ++j) {
        const auto& t = tris[m_prims[j]];
        sum += (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]);
      }
    } else {
      sum = areaNormal[nd.first] + areaNormal[nd.first + 1];
    }
    areaNormal[ni] = sum;
    const double sn = sum.norm();
    const Vec3 unit = sn > 0 && std::isfinite(sn) ? Vec3(sum / sn) : Vec3(0, 0, 1);
    for (int i = 0; i < 3; ++i) out[i] = static_cast<float>(unit[i]);
  }
  // Second pass, from the stored (float) directions: the slab must hold for them exactly.
  for (size_t ni = nn; ni-- > 0;) {
    const Node& nd = m_nodes[ni];
    float* out = &m_normalSlabs[ni * kNormalSlab];
    const Vec3 n = Vec3(out[0], out[1], out[2]);
    double lo = kInf, hi = -kInf;
    if (nd.count != 0) {
      for (uint32_t j = nd.first; j < nd.first + nd.count; ++j)
        for (uint32_t v : tris[m_prims[j]]) {
          const double d = n.dot(vertices[v]);
          lo = std::min(lo, d);
          hi = std::max(hi, d);
        }
    } else {
      // Each child lies in its box and its own normal slab: bound n.x over that intersection.
      for (uint32_t ch = nd.first; ch <= nd.first + 1; ++ch) {
        const float* s = slabs(ch);
        const float* cs = &m_normalSlabs[size_t(ch) * kNormalSlab];
        const Vec3 c(0.5 * (double(s[0]) + s[1]), 0.5 * (double(s[2]) + s[3]), 0.5 * (double(s[4]) + s[5]));
        const Vec3 half(0.5 * (double(s[1]) - s[0]), 0.5 * (double(s[3]) - s[2]), 0.5 * (double(s[5]) - s[4]));
        const Vec3 m(cs[0], cs[1], cs[2]);
        const double nc = n.dot(c);
        // Box alone.
        const double boxR = std::abs(n.x()) * half.x() + std::abs(n.y()) * half.y() + std::abs(n.z()) * half.z();
        double a = nc - boxR, b = nc + boxR;
        // Child slab along m plus the box for the rest of n.
        const double mm = m.squaredNorm();
        if (mm > 0) {
          const double alpha = n.dot(m) / mm;
          const Vec3 perp = n - alpha * m;
          const double pr = std::abs(perp.x()) * half.x() + std::abs(perp.y()) * half.y() + std::abs(perp.z()) * half.z();
          const double mc = m.dot(c);
          const double l = double(cs[3]) - mc, h = double(cs[4]) - mc;
          const double lo2 = alpha >= 0 ? alpha * l : alpha * h, hi2 = alpha >= 0 ? alpha * h : alpha * l;
          a = std::max(a, nc + lo2 - pr);
          b = std::min(b, nc + hi2 + pr);
        }
        lo = std::min(lo, a);
        hi = std::max(hi, b);
      }
    }
    out[3] = slabLo(lo);
    out[4] = slabHi(hi);
  }
}

KdopTree::Data KdopTree::exportData() const {
  Data d;
  d.k = m_k;
  d.nodes.resize(2 * m_nodes.size());
  for (size_t i = 0; i < m_nodes.size(); ++i) {
    d.nodes[2 * i] = m_nodes[i].first;
    d.nodes[2 * i + 1] = m_nodes[i].count;
  }
  d.slabs = m_slabs;
  d.prims = m_prims;
  d.normalSlabs = m_normalSlabs;
  return d;
}

KdopTree KdopTree::fromData(Data data, size_t primitiveCount, bool triangles, const std::string& what) {
  auto fail = [&](const std::string& problem) { throw InputError(what, problem); };
  if (data.version != Data::kVersion)
    fail("tree format version " + std::to_string(data.version) + ", expected " + std::to_string(Data::kVersion));
  if (data.k != 6 && data.k != 14 && data.k != 18 && data.k != 26) fail("k = " + std::to_string(data.k));
  KdopTree t;
  t.m_k = data.k;
  if (data.nodes.size() % 2 != 0) fail("odd node array");
  const size_t nn = data.nodes.size() / 2;
  if (primitiveCount == 0) {
    if (nn != 0 || !data.slabs.empty() || !data.prims.empty() || !data.normalSlabs.empty())
      fail("arrays for an empty tree");
    return t;
  }
  if (nn == 0) fail("no nodes for " + std::to_string(primitiveCount) + " primitives");
  if (nn >= (size_t(1) << 31)) fail("too many nodes");
  if (data.slabs.size() != nn * size_t(data.k))
    fail(std::to_string(data.slabs.size()) + " slab values for " + std::to_string(nn) + " nodes");
  if (data.prims.size() != primitiveCount)
    fail(std::to_string(data.prims.size()) + " primitive indices for " + std::to_string(primitiveCount) + " primitives");
  if (data.normalSlabs.size() != (triangles ? nn * size_t(kNormalSlab) : 0))
    fail(std::to_string(data.normalSlabs.size()) + " normal-slab values for " + std::to_string(nn) + " nodes");
  for (size_t i = 0; i < data.slabs.size(); i += 2)
    if (!std::isfinite(data.slabs[i]) || !std::isfinite(data.slabs[i + 1]) || !(data.slabs[i] <= data.slabs[i + 1]))
      fail("node " + std::to_string(i / size_t(data.k)) + " has a non-finite or empty slab");
  for (size_t i = 0; i < data.normalSlabs.size(); i += kNormalSlab) {
    const float* v = &data.normalSlabs[i];
    for (int j = 0; j < kNormalSlab; ++j)
      if (!std::isfinite(v[j])) fail("node " + std::to_string(i / kNormalSlab) + " has a non-finite normal slab");
    if (!(v[3] <= v[4]) || !(double(v[0]) * v[0] + double(v[1]) * v[1] + double(v[2]) * v[2] > 0.25))
      fail("node " + std::to_string(i / kNormalSlab) + " has an invalid normal slab");
  }
  std::vector<uint8_t> seen(primitiveCount, 0);
  for (uint32_t p : data.prims) {
    if (p >= primitiveCount) fail("primitive index " + std::to_string(p) + " out of range");
    if (seen[p]) fail("primitive " + std::to_string(p) + " listed twice");
    seen[p] = 1;
  }
  // Node links: children after their parent, each non-root node reached exactly once.
  std::vector<uint8_t> depth(nn, 0);
  depth[0] = 1;
  int maxDepth = 1;
  for (size_t i = 0; i < nn; ++i) {
    if (depth[i] == 0) fail("node " + std::to_string(i) + " is not reached from the root");
    const uint32_t first = data.nodes[2 * i], count = data.nodes[2 * i + 1];
    if (count == 0) {
      if (first <= i || size_t(first) + 1 >= nn) fail("node " + std::to_string(i) + " has children out of range");
      for (uint32_t c = first; c <= first + 1; ++c) {
        if (depth[c] != 0) fail("node " + std::to_string(c) + " has two parents");
        if (depth[i] >= 119) fail("tree deeper than 119 levels");
        depth[c] = uint8_t(depth[i] + 1);
        maxDepth = std::max(maxDepth, int(depth[c]));
      }
    } else if (count > 64 || size_t(first) + count > primitiveCount) {
      fail("leaf " + std::to_string(i) + " has a primitive range out of bounds");
    }
  }
  t.m_depth = maxDepth;
  t.m_nodes.resize(nn);
  for (size_t i = 0; i < nn; ++i) t.m_nodes[i] = Node{data.nodes[2 * i], data.nodes[2 * i + 1]};
  t.m_slabs = std::move(data.slabs);
  t.m_prims = std::move(data.prims);
  t.m_normalSlabs = std::move(data.normalSlabs);
  return t;
}

} // namespace hc
