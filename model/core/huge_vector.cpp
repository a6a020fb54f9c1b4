#include "model/core/huge_vector.h"
#include <algorithm>
#include <cstdlib>
#include <new>
#ifdef __linux__
#include <sys/mman.h>
#endif

namespace hc::detail {

void* hugePageAlloc(size_t bytes) {
  constexpr size_t kHuge = size_t(2) << 20;
  const bool huge = bytes >= kHuge / 2;
  const size_t align = huge ? kHuge : 128;
  const size_t size = (std::max<size_t>(bytes, 1) + align - 1) / align * align;
  void* p = std::aligned_alloc(align, size);
  if (!p) throw std::bad_alloc();
#ifdef __linux__
  if (huge) madvise(p, size, MADV_HUGEPAGE); // a hint: without it the pages are small
#endif
  return p;
}

void hugePageFree(void* p) noexcept { std::free(p); }

} // namespace hc::detail
