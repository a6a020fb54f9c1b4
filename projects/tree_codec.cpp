#include "projects/tree_codec.h"
#include "model/core/error.h"
#include <cstdint>
#include <cstdio>
#include <cstring>

namespace hc {

namespace {

constexpr char kMagic[4] = {'H', 'C', 'K', 'T'};

// Writes into a buffer sized beforehand (memcpy at a cursor).
struct Writer {
  unsigned char* p;
  template <class T>
  void put(const T& v) {
    std::memcpy(p, &v, sizeof(T));
    p += sizeof(T);
  }
  template <class T>
  void putArray(const std::vector<T>& v) {
    if (!v.empty()) std::memcpy(p, v.data(), v.size() * sizeof(T));
    p += v.size() * sizeof(T);
  }
};

constexpr size_t kTreeHeaderBytes = 4 + 4 + 4 * 8;

size_t treeBytes(const KdopTree::Data& d) {
  return kTreeHeaderBytes + 4 * (d.nodes.size() + d.slabs.size() + d.prims.size() + d.normalSlabs.size());
}

struct Reader {
  const unsigned char* p;
  size_t left;
  const std::string& what;
  void need(size_t n, const char* item) const {
    if (n > left) throw InputError(what, std::string("tree blob truncated (") + item + ")");
  }
  template <class T>
  T get(const char* item) {
    need(sizeof(T), item);
    T v;
    std::memcpy(&v, p, sizeof(T));
    p += sizeof(T);
    left -= sizeof(T);
    return v;
  }
  template <class T>
  void getArray(std::vector<T>& v, uint64_t count, const char* item) {
    if (count > left / sizeof(T)) throw InputError(what, std::string("tree blob truncated (") + item + ")");
    if (reinterpret_cast<uintptr_t>(p) % alignof(T) == 0) { // one pass: no zero fill first
      const T* first = reinterpret_cast<const T*>(p);
      v.assign(first, first + size_t(count));
    } else {
      v.resize(size_t(count));
      if (count) std::memcpy(v.data(), p, size_t(count) * sizeof(T));
    }
    p += size_t(count) * sizeof(T);
    left -= size_t(count) * sizeof(T);
  }
};

} // namespace

std::vector<unsigned char> encodeTrees(const PartModelTrees& trees) {
  std::vector<unsigned char> out(12 + treeBytes(trees.triangles) + treeBytes(trees.points));
  Writer w{out.data()};
  std::memcpy(w.p, kMagic, 4);
  w.p += 4;
  w.put(kTreeBlobVersion);
  w.put(trees.version);
  for (const KdopTree::Data* d : {&trees.triangles, &trees.points}) {
    w.put(d->version);
    w.put(d->k);
    w.put(uint64_t(d->nodes.size()));
    w.put(uint64_t(d->slabs.size()));
    w.put(uint64_t(d->prims.size()));
    w.put(uint64_t(d->normalSlabs.size()));
    w.putArray(d->nodes);
    w.putArray(d->slabs);
    w.putArray(d->prims);
    w.putArray(d->normalSlabs);
  }
  HC_ASSERT(w.p == out.data() + out.size(), "tree blob size");
  return out;
}

PartModelTrees decodeTrees(const void* data, size_t bytes, const std::string& what) {
  Reader r{static_cast<const unsigned char*>(data), bytes, what};
  if (!data || bytes < 4 || std::memcmp(data, kMagic, 4) != 0) throw InputError(what, "not a tree blob (bad magic)");
  r.p += 4;
  r.left -= 4;
  const auto blobVersion = r.get<uint32_t>("header");
  if (blobVersion != kTreeBlobVersion)
    throw InputError(what, "tree blob version " + std::to_string(blobVersion) + ", expected " +
                               std::to_string(kTreeBlobVersion));
  PartModelTrees t;
  t.version = r.get<uint32_t>("header");
  for (KdopTree::Data* d : {&t.triangles, &t.points}) {
    d->version = r.get<uint32_t>("tree header");
    d->k = r.get<int32_t>("tree header");
    const auto nNodes = r.get<uint64_t>("tree header"), nSlabs = r.get<uint64_t>("tree header"),
               nPrims = r.get<uint64_t>("tree header"), nNormal = r.get<uint64_t>("tree header");
    r.getArray(d->nodes, nNodes, "nodes");
    r.getArray(d->slabs, nSlabs, "slabs");
    r.getArray(d->prims, nPrims, "primitive indices");
    r.getArray(d->normalSlabs, nNormal, "normal slabs");
  }
  if (r.left != 0) throw InputError(what, std::to_string(r.left) + " bytes after the trees");
  return t;
}

std::string meshContentHash(const TriMesh& mesh) {
  uint64_t h = 0xcbf29ce484222325ull;
  auto mix = [&h](uint64_t w) { h = (h ^ w) * 0x100000001b3ull; };
  auto words = [&](const void* p, size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    size_t i = 0;
    for (; i + 8 <= n; i += 8) {
      uint64_t w;
      std::memcpy(&w, c + i, 8);
      mix(w);
    }
    uint64_t tail = 0;
    if (i < n) {
      std::memcpy(&tail, c + i, n - i);
      mix(tail);
    }
  };
  mix(mesh.vertices.size());
  mix(mesh.triangles.size());
  words(mesh.vertices.data(), mesh.vertices.size() * sizeof(Vec3));
  words(mesh.triangles.data(), mesh.triangles.size() * sizeof(mesh.triangles[0]));
  char buf[40];
  std::snprintf(buf, sizeof buf, "fnv1a64w:%016llx", static_cast<unsigned long long>(h));
  return buf;
}

} // namespace hc
