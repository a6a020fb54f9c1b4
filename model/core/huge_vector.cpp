#include "model/core/huge_vector.h"
#include <cstdint>
#include <cstdlib>
#include <new>
#ifdef __linux__
#include <sys/mman.h>
#endif

namespace hc {

namespace {
constexpr uintptr_t kHugePage = uintptr_t(2) << 20;
}

void adviseHugePages(void* p, size_t bytes) noexcept {
  if (!p || bytes == 0) return;
#ifdef MADV_HUGEPAGE
  const uintptr_t begin = reinterpret_cast<uintptr_t>(p), end = begin + bytes;
  const uintptr_t hugeBegin = (begin + kHugePage - 1) & ~(kHugePage - 1), hugeEnd = end & ~(kHugePage - 1);
  if (hugeEnd > hugeBegin) (void)::madvise(reinterpret_cast<void*>(hugeBegin), hugeEnd - hugeBegin, MADV_HUGEPAGE);
#endif
}

void adviseBulkWrite(void* p, size_t bytes) noexcept {
  if (!p || bytes == 0) return;
  adviseHugePages(p, bytes);
#ifdef MADV_POPULATE_WRITE
  // Outward to whole pages: the pages holding the first and the last byte are this array's.
  constexpr uintptr_t kPage = 4096;
  const uintptr_t begin = reinterpret_cast<uintptr_t>(p), end = begin + bytes;
  const uintptr_t pageBegin = begin & ~(kPage - 1), pageEnd = (end + kPage - 1) & ~(kPage - 1);
  (void)::madvise(reinterpret_cast<void*>(pageBegin), pageEnd - pageBegin, MADV_POPULATE_WRITE);
#endif
}

} // namespace hc

namespace hc::detail {

void* hugePageAlloc(size_t bytes) {
  const bool huge = bytes >= kHugePage / 2;
  const size_t align = huge ? size_t(kHugePage) : 128;
  const size_t size = (std::max<size_t>(bytes, 1) + align - 1) / align * align;
  void* p = std::aligned_alloc(align, size);
  if (!p) throw std::bad_alloc();
  if (huge) adviseHugePages(p, size); // the whole block: it starts and ends on 2 MiB boundaries
  return p;
}

void hugePageFree(void* p) noexcept { std::free(p); }

} // namespace hc::detail
