#pragma once
// Timing helpers shared by the bench commands: per-query thread CPU time (leaves out the time
// the scheduler gives other processes on a shared machine) and nearest-rank percentiles.
#include <algorithm>
#include <cmath>
#include <ctime>
#include <vector>

namespace hc::app {

inline double threadCpuUs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) * 1e6 + double(ts.tv_nsec) * 1e-3;
}

// Nearest-rank percentile (q in [0, 1]) of v; 0 for an empty v.
inline double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, size_t(std::max(1.0, std::ceil(q * double(v.size()))) - 1));
  return v[i];
}

} // namespace hc::app
