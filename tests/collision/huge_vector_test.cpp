// model/core/huge_vector.h, the one huge-page helper: HugeVector's alignment (2 MiB for blocks
// of 1 MiB and more, 128 bytes below), readBulk's copy in pieces of at most 64 KiB (every
// element in place, any vector reused), and the advice on ranges of any alignment (never fails,
// the memory stays as it was and writable).
#include "model/core/huge_vector.h"
#include <gtest/gtest.h>
#include <cstdint>
#include <numeric>

namespace hc {
namespace {

TEST(HugeVector, LargeBlocksOnHugePageBoundariesSmallOnes128) {
  detail::HugeVector<float> big(size_t(1) << 20); // 4 MiB
  EXPECT_EQ(reinterpret_cast<uintptr_t>(big.data()) % (uintptr_t(2) << 20), 0u);
  detail::HugeVector<uint32_t> small(100);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(small.data()) % 128, 0u);
  std::iota(big.begin(), big.end(), 0.0f);
  EXPECT_EQ(big.back(), float(big.size() - 1));
}

TEST(HugeVector, ReadBulkCopiesEveryElementInSmallPieces) {
  for (size_t n : {size_t(0), size_t(1), size_t(16383), size_t(16384), size_t(700001)}) {
    SCOPED_TRACE(n);
    std::vector<uint32_t> src(n);
    std::iota(src.begin(), src.end(), 7u);
    std::vector<uint32_t> v{1, 2, 3}; // reused: its old contents go
    size_t calls = 0, largest = 0;
    readBulk(v, n, [&](uint32_t* dst, size_t count, size_t from) {
      ++calls;
      largest = std::max(largest, count);
      ASSERT_LE(from + count, n);
      std::copy(src.begin() + std::ptrdiff_t(from), src.begin() + std::ptrdiff_t(from + count), dst);
    });
    EXPECT_EQ(v, src);
    EXPECT_LE(largest * sizeof(uint32_t), size_t(64) << 10);
    EXPECT_EQ(calls, (n + 16383) / 16384);
  }
}

TEST(HugeVector, AdviceOnAnyRangeKeepsTheMemory) {
  std::vector<unsigned char> buf((size_t(5) << 20) + 123, 0x5A);
  adviseHugePages(nullptr, 100);
  adviseBulkWrite(nullptr, 100);
  adviseHugePages(buf.data(), 0);
  for (size_t off : {size_t(0), size_t(1), size_t(4095), size_t(4097)}) {
    adviseHugePages(buf.data() + off, buf.size() - off - 17);
    adviseBulkWrite(buf.data() + off, buf.size() - off - 17);
  }
  for (size_t i = 0; i < buf.size(); i += 4096) ASSERT_EQ(buf[i], 0x5A) << i;
  EXPECT_EQ(buf.back(), 0x5A);
  buf[buf.size() / 2] = 1;
  EXPECT_EQ(buf[buf.size() / 2], 1);
  std::vector<double> fresh;
  reserveBulk(fresh, size_t(1) << 18); // 2 MiB: advised
  EXPECT_GE(fresh.capacity(), size_t(1) << 18);
  EXPECT_TRUE(fresh.empty());
}

} // namespace
} // namespace hc
