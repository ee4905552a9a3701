#pragma once
// What flexarm-bench-loop computes from its measurements: percentiles of a set of latencies
// and the plant's per-sample timing log (--latency-log of flexarm-plant).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace flexarm::bench {

struct LatencySummary {
  double p50_us = 0.0;  ///< nearest-rank percentiles (plant/loop_timing.hpp), in us
  double p90_us = 0.0;
  double p99_us = 0.0;
  double max_us = 0.0;
  std::size_t samples = 0;  ///< latencies counted
  std::size_t lost = 0;     ///< entries without a latency (negative values)
};

/// Percentiles of `latencies_ns`; negative entries (no reply) are counted as lost, not in the
/// percentiles. All zero when nothing was measured. Never throws except std::bad_alloc.
LatencySummary summarize(const std::vector<std::int64_t>& latencies_ns);

struct LoopLog {
  std::vector<std::int64_t> latency_ns;  ///< one per commanded sample (-1: never arrived)
  std::size_t commanded = 0;             ///< samples t < N over all trials
  std::size_t misses = 0;
  std::size_t longest_miss_run = 0;      ///< within a trial
  std::size_t trials = 0;
  std::uint64_t wake_max_ns = 0;
};

/// Reads the plant's CSV (header trial,index,published_ns,latency_ns,missed,wake_ns). The last
/// sample of a trial (latency -1, not missed: it has no command) is not a commanded sample.
/// Throws std::runtime_error naming the file and the line when it cannot be opened or a line
/// does not have six integer fields.
LoopLog readLatencyLog(const std::string& path);

}  // namespace flexarm::bench
