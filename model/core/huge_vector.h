#pragma once
// Memory for large arrays read at random (k-DOP node records, leaf points, the marker's tree):
// 128-byte aligned; blocks of 1 MiB and more on 2 MiB boundaries with transparent huge pages
// requested (Linux), so the scattered reads of a query miss the TLB less. A hint only: where the
// kernel gives small pages the arrays work the same.
#include <cstddef>
#include <vector>

namespace hc::detail {

// Throws std::bad_alloc.
void* hugePageAlloc(size_t bytes);
void hugePageFree(void* p) noexcept;

template <class T>
struct HugePageAllocator {
  using value_type = T;
  HugePageAllocator() = default;
  template <class U>
  HugePageAllocator(const HugePageAllocator<U>&) {}
  T* allocate(size_t n) { return static_cast<T*>(hugePageAlloc(n * sizeof(T))); }
  void deallocate(T* p, size_t) noexcept { hugePageFree(p); }
  template <class U>
  bool operator==(const HugePageAllocator<U>&) const { return true; }
};

template <class T>
using HugeVector = std::vector<T, HugePageAllocator<T>>;

} // namespace hc::detail
