#include "haptics/servo_stats.h"
#include <algorithm>
#include <cmath>
#include <cstdio>

namespace hc {

static size_t binOf(double ms) {
  // Clamp in floating point first: converting an out-of-range double to int is undefined.
  const double us = std::isfinite(ms) ? std::clamp(ms * 1000.0, 0.0, double(ServoStats::kBins - 1)) : double(ServoStats::kBins - 1);
  return size_t(us);
}

void ServoStats::addTick(double periodError_ms, double compute_ms, bool first) {
  ++ticks;
  maxCompute_ms = std::max(maxCompute_ms, compute_ms);
  sumCompute_ms += compute_ms;
  computeHist_us[binOf(compute_ms)]++;
  if (first) return;
  maxPeriodError_ms = std::max(maxPeriodError_ms, periodError_ms);
  periodErrorHist_us[binOf(periodError_ms)]++;
}

static double quantile(const std::array<uint32_t, ServoStats::kBins>& h, double q, double maxv) {
  uint64_t total = 0;
  for (auto c : h) total += c;
  if (total == 0) return 0;
  const double want = q * double(total);
  uint64_t acc = 0;
  for (int i = 0; i < ServoStats::kBins; ++i) {
    acc += h[size_t(i)];
    if (double(acc) >= want) return std::min(maxv, (i + 1) / 1000.0);
  }
  return maxv;
}

double ServoStats::periodErrorQuantile_ms(double q) const {
  return quantile(periodErrorHist_us, q, maxPeriodError_ms);
}
double ServoStats::computeQuantile_ms(double q) const { return quantile(computeHist_us, q, maxCompute_ms); }

void ServoStats::addWakeLatency(double us) {
  const double v = std::isfinite(us) ? std::max(0.0, us) : 0.0;
  maxWakeLatency_us = std::max(maxWakeLatency_us, v);
  wakeLatencyHist_us[binOf(v / 1000.0)]++;
}

double ServoStats::wakeLatencyQuantile_us(double q) const {
  return 1000.0 * quantile(wakeLatencyHist_us, q, maxWakeLatency_us / 1000.0);
}

static const int kCoarseEdges[] = {0, 1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, ServoStats::kBins};

std::vector<ServoStats::Bin> ServoStats::periodErrorBins() const {
  std::vector<Bin> bins;
  for (size_t e = 0; e + 1 < std::size(kCoarseEdges); ++e) {
    Bin b;
    b.lo_us = kCoarseEdges[e];
    b.hi_us = kCoarseEdges[e + 1];
    for (int i = b.lo_us; i < b.hi_us; ++i) b.count += periodErrorHist_us[size_t(i)];
    bins.push_back(b);
  }
  return bins;
}

std::string ServoStats::histogramText() const {
  std::string s;
  char line[96];
  const auto bins = periodErrorBins();
  for (size_t e = 0; e < bins.size(); ++e) {
    std::snprintf(line, sizeof line, "  %5d-%-5d us %s: %llu\n", bins[e].lo_us, bins[e].hi_us,
                  e + 1 == bins.size() ? "+" : " ", (unsigned long long)bins[e].count);
    s += line;
  }
  return s;
}

} // namespace hc
