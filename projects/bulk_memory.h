#pragma once
// Large arrays read from a project file (meshes, k-DOP trees: tens of MB each) are written once
// into fresh memory. Touching fresh memory 4 KiB page by page costs a fault per page, which on a
// virtual machine dominates the whole load (measured here: ~4 ms per MB, against ~0.1 ms per MB
// for memcpy). readBulk fills a vector from a reader: capacity reserved at once with huge pages
// asked for (advice; ignored where unsupported), then appended through a small buffer that stays
// in cache, so the array is written once (no zero fill before the copy).
#include <algorithm>
#include <cstddef>
#include <vector>

namespace hc {

// Advice for [p, p + bytes): transparent huge pages on its 2 MiB-aligned interior, then
// populate it writable. Never fails (advice the kernel refuses is skipped).
void adviseBulkWrite(void* p, size_t bytes);

// Empties v and reserves n elements, advised as above when they are large.
template <class T>
void reserveBulk(std::vector<T>& v, size_t n) {
  constexpr size_t kBulk = size_t(1) << 20;
  v.clear();
  if (n * sizeof(T) >= kBulk && n > v.capacity()) {
    std::vector<T>().swap(v);
    v.reserve(n);
    adviseBulkWrite(v.data(), n * sizeof(T));
  }
  v.reserve(n);
}

// v = n elements read by read(dst, count, offsetElements) in pieces of at most 64 KiB.
template <class T, class Read>
void readBulk(std::vector<T>& v, size_t n, Read&& read) {
  reserveBulk(v, n);
  std::vector<T> piece(std::min(n, std::max<size_t>(1, (size_t(64) << 10) / sizeof(T))));
  for (size_t done = 0; done < n;) {
    const size_t m = std::min(piece.size(), n - done);
    read(piece.data(), m, done);
    v.insert(v.end(), piece.begin(), piece.begin() + std::ptrdiff_t(m));
    done += m;
  }
}

} // namespace hc
