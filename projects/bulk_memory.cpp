#include "projects/bulk_memory.h"
#include <cstdint>
#include <sys/mman.h>

namespace hc {

void adviseBulkWrite(void* p, size_t bytes) {
  if (!p || bytes == 0) return;
  const uintptr_t begin = reinterpret_cast<uintptr_t>(p), end = begin + bytes;
#ifdef MADV_HUGEPAGE
  constexpr uintptr_t kHuge = uintptr_t(2) << 20;
  const uintptr_t hugeBegin = (begin + kHuge - 1) & ~(kHuge - 1), hugeEnd = end & ~(kHuge - 1);
  if (hugeEnd > hugeBegin) (void)::madvise(reinterpret_cast<void*>(hugeBegin), hugeEnd - hugeBegin, MADV_HUGEPAGE);
#endif
#ifdef MADV_POPULATE_WRITE
  // Outward to whole pages: the pages holding the first and the last byte are this array's.
  constexpr uintptr_t kPage = 4096;
  const uintptr_t pageBegin = begin & ~(kPage - 1), pageEnd = (end + kPage - 1) & ~(kPage - 1);
  (void)::madvise(reinterpret_cast<void*>(pageBegin), pageEnd - pageBegin, MADV_POPULATE_WRITE);
#endif
}

} // namespace hc
