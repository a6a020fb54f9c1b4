#pragma once
// Per-tick timing statistics of the servo loop: period error (|start-to-start - nominal|),
// compute time of the tick (read -> step -> write), overruns, histograms in 1 us bins.
// Filled by the servo thread only; read it after stop() or from a copy.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace hc {

struct ServoStats {
  static constexpr int kBins = 2000; // 1 us bins, 0..1999 us; the last bin holds everything above
  uint64_t ticks = 0;
  uint64_t overruns = 0;       // ticks whose compute time exceeded the period or that started
                               // more than one period late
  uint64_t watchdogTrips = 0;  // times the watchdog started ramping the force down
  double elapsed_s = 0;        // first tick start to last tick start
  double maxPeriodError_ms = 0;
  double maxCompute_ms = 0;
  double sumCompute_ms = 0;
  double maxWakeLatency_us = 0; // how late clock_nanosleep returned, worst case
  double maxSpinMargin_us = 0;  // the largest margin the adaptive rule chose
  std::array<uint32_t, kBins> wakeLatencyHist_us{};
  std::array<uint32_t, kBins> periodErrorHist_us{};
  std::array<uint32_t, kBins> computeHist_us{};

  void addTick(double periodError_ms, double compute_ms, bool first);
  double rate_hz() const { return elapsed_s > 0 && ticks > 1 ? double(ticks - 1) / elapsed_s : 0; }
  // Quantile q in [0, 1] of the period error [ms] (bin upper edge, so never optimistic by more
  // than 1 us; the exact maximum is maxPeriodError_ms).
  double periodErrorQuantile_ms(double q) const;
  double computeQuantile_ms(double q) const;
  // Wake-up latency of the sleep before each tick (run() only), quantile in microseconds.
  void addWakeLatency(double us);
  double wakeLatencyQuantile_us(double q) const;
  // The period-error histogram over coarse bins (0-1, 1-2, 2-5, 5-10, ... 1000-2000+ us); the
  // last bin also holds everything above 2 ms.
  struct Bin {
    int lo_us = 0, hi_us = 0;
    uint64_t count = 0;
  };
  std::vector<Bin> periodErrorBins() const;
  // The same histogram as text lines "lo-hi us: count".
  std::string histogramText() const;
};

} // namespace hc
