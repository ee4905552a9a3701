#pragma once
// LoopTiming: the realtime plant's schedule and its timing statistics, free of DDS and of any
// clock (every time is a CLOCK_MONOTONIC value in ns handed in by the caller, so tests drive it
// with a fake clock).
//
// Schedule (absolute deadlines, no drift):
//   sample deadline   d(t) = t0 + round(t T 1e9)          computed from t, never by adding T
//   apply point       a(t) = max(d(t), s(t)) + B           s(t): when sample t was published,
//                                                          B = budget x T
// The controller thus always has the budget B from the moment the sample left the plant; a
// late wake-up shifts that one sample's apply point, not the grid.
//
// Per sample t < N (the node calls onSample, then onApply at the apply point):
//   latency(t) = c(t) - s(t)    c(t): when the command for t arrived at the plant
//   miss(t)    = no command for t had arrived by a(t) (c(t) > a(t) or none at all)
//   late(t)    = s(t) > d(t) + B: the plant itself woke after the apply deadline of its period
//   wake(t)    = s(t) - d(t)
// Sample N (the last of a trial) is published but has no command: onSample only.
//
// Statistics, over two scopes:
//   window()  the last `window_samples` samples (e.g. one second), for periodic diagnostics;
//   trial()   every sample of the trial since startTrial().
// Latency percentiles are over the samples whose command arrived (misses are counted apart);
// the p-th percentile is the sample of rank ceil(p n / 100) (nearest rank, 1-based).
//
// Memory: every buffer is sized at construction (window) or by startTrial (the trial's N); the
// per-sample calls (onSample, onApply) never allocate and never throw. Not thread-safe: the
// plant's loop thread owns it.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "node/percentile.hpp"

namespace flexarm::plant {

// One scope's statistics. Times in ns.
struct LoopStats {
  std::uint64_t first_ns = 0;        ///< publication of the first sample of the scope
  std::uint64_t last_ns = 0;         ///< publication of its last sample
  std::uint32_t samples = 0;         ///< samples published in the scope
  std::uint32_t answered = 0;        ///< samples whose command arrived (latency known)
  std::uint32_t misses = 0;          ///< see the file comment
  std::uint32_t longest_miss_run = 0;  ///< most consecutive misses
  std::uint32_t late_samples = 0;    ///< see the file comment
  double rate_hz = 0.0;              ///< (samples - 1) / (last - first); 0 below 2 samples
  std::uint64_t latency_p50_ns = 0;  ///< over `answered` samples; 0 when none
  std::uint64_t latency_p90_ns = 0;
  std::uint64_t latency_p99_ns = 0;
  std::uint64_t latency_max_ns = 0;
  std::uint64_t wake_max_ns = 0;     ///< largest s(t) - d(t)
};

// node/percentile.hpp: the nearest-rank p-th percentile, reordering `values`.
using node::nearestRankPercentile;

class LoopTiming {
 public:
  static constexpr std::uint64_t kNoLatency = ~std::uint64_t{0};

  /// period_s: T > 0 (seconds, finite); budget: B / T in (0, 1); window_samples >= 1.
  /// Throws std::invalid_argument naming the argument and its value otherwise.
  LoopTiming(double period_s, double budget, std::size_t window_samples);

  /// Starts a trial whose first deadline is t0_ns, for samples 0 .. N (`samples` = N + 1
  /// published samples at most). Clears both scopes. Allocates the trial buffers (not on the
  /// loop path). Throws std::bad_alloc at most.
  void startTrial(std::uint64_t t0_ns, std::size_t samples);

  /// d(t). Never throws.
  std::uint64_t sampleDeadline(std::uint64_t t) const noexcept;

  /// Sample t was published at `published_ns`; returns its apply point a(t). Samples must come
  /// in order t = 0, 1, ... (the node's loop guarantees it). Never throws.
  std::uint64_t onSample(std::uint64_t t, std::uint64_t published_ns) noexcept;

  /// At the apply point of the last sample passed to onSample: `arrival_ns` is when its
  /// command arrived (nullopt: none yet); `held` false when the plant had no valid command to
  /// apply whatever the timing (e.g. it was rejected). Returns whether it is a miss: !held, no
  /// arrival, or an arrival after the apply point. Never throws.
  bool onApply(std::optional<std::uint64_t> arrival_ns, bool held = true) noexcept;

  /// The command for an earlier sample t arrived at `arrival_ns`, after that sample's apply
  /// point (it was a miss and was not applied): records its latency so that the statistics
  /// show how late it was. Ignored when t was not published in this trial or already has a
  /// latency. Never throws.
  void onLateArrival(std::uint64_t t, std::uint64_t arrival_ns) noexcept;

  /// Statistics of the last `window_samples` samples (fewer at the start of a trial).
  /// Not on the loop path: copies and partially sorts a window's latencies. Never throws.
  LoopStats window() const noexcept;

  /// Statistics of the whole trial so far. Copies and sorts the trial's latencies: call it
  /// once the trial is over. Throws std::bad_alloc at most.
  LoopStats trial() const;

  /// Samples published since the last call to takeWindowDue() that returned true, reaching
  /// `window_samples`: time for a periodic diagnostics message. Never throws.
  bool takeWindowDue() noexcept;

  /// Per published sample of the trial, in order: latency in ns (kNoLatency when the command
  /// never arrived, and for sample N), and whether it was a miss.
  const std::vector<std::uint64_t>& trialPublished() const noexcept { return published_; }
  const std::vector<std::uint64_t>& trialLatencies() const noexcept { return latency_; }
  const std::vector<std::uint64_t>& trialWakeLateness() const noexcept { return wake_; }
  const std::vector<bool>& trialMisses() const noexcept { return missed_; }

  std::uint64_t periodNs() const noexcept { return period_ns_; }
  std::uint64_t budgetNs() const noexcept { return budget_ns_; }
  std::size_t windowSamples() const noexcept { return window_; }

 private:
  LoopStats stats(std::size_t from, std::size_t to, std::vector<std::uint64_t>& scratch) const
      noexcept;

  double period_s_;
  std::uint64_t period_ns_;
  std::uint64_t budget_ns_;
  std::size_t window_;
  std::uint64_t t0_ = 0;
  std::uint64_t pending_published_ = 0;  ///< s(t) of the sample awaiting onApply
  std::uint64_t pending_apply_ = 0;      ///< a(t) of that sample
  bool pending_ = false;
  bool pending_recorded_ = false;  ///< that sample is in the trial record (within capacity)
  std::size_t since_window_ = 0;
  // Per published sample of the trial (reserved by startTrial).
  std::vector<std::uint64_t> published_;
  std::vector<std::uint64_t> latency_;
  std::vector<std::uint64_t> wake_;
  std::vector<bool> missed_;
  std::vector<bool> late_;
  mutable std::vector<std::uint64_t> scratch_;  ///< window() percentiles, window_ entries
};

}  // namespace flexarm::plant
