#pragma once
// Large arrays read from a project file (meshes, k-DOP trees: tens of MB each) are written once
// into fresh memory. Touching fresh memory 4 KiB page by page costs a fault per page, which on a
// virtual machine dominates the whole load (measured here: ~4 ms per MB, against ~0.1 ms per MB
// for memcpy). resizeForRead sizes a vector for such a read: it asks the kernel for huge pages
// on the array and to populate it in one call (both advice; ignored where unsupported), then
// value-initialises it as resize() does.
#include <cstddef>
#include <vector>

namespace hc {

// Advice for [p, p + bytes): transparent huge pages on its 2 MiB-aligned interior, then
// populate it writable. Never fails (advice the kernel refuses is skipped).
void adviseBulkWrite(void* p, size_t bytes);

template <class T>
void resizeForRead(std::vector<T>& v, size_t n) {
  constexpr size_t kBulk = size_t(1) << 20;
  if (n * sizeof(T) >= kBulk && n > v.capacity()) {
    std::vector<T>().swap(v);
    v.reserve(n);
    adviseBulkWrite(v.data(), n * sizeof(T));
  }
  v.resize(n);
}

} // namespace hc
