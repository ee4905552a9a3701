#include "plant/loop_timing.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace flexarm::plant {

LoopTiming::LoopTiming(double period_s, double budget, std::size_t window_samples)
    : period_s_(period_s), window_(window_samples) {
  if (!std::isfinite(period_s) || period_s <= 0.0) {
    std::ostringstream msg;
    msg << "LoopTiming: period must be finite and > 0 s, got " << period_s;
    throw std::invalid_argument(msg.str());
  }
  if (!std::isfinite(budget) || budget <= 0.0 || budget >= 1.0) {
    std::ostringstream msg;
    msg << "LoopTiming: budget must be in (0, 1) of the period, got " << budget;
    throw std::invalid_argument(msg.str());
  }
  if (window_samples == 0) throw std::invalid_argument("LoopTiming: window_samples must be >= 1");
  period_ns_ = static_cast<std::uint64_t>(std::llround(period_s * 1e9));
  budget_ns_ = static_cast<std::uint64_t>(std::llround(budget * period_s * 1e9));
  scratch_.reserve(window_);
}

void LoopTiming::startTrial(std::uint64_t t0_ns, std::size_t samples) {
  t0_ = t0_ns;
  pending_ = false;
  since_window_ = 0;
  for (auto* v : {&published_, &latency_, &wake_}) {
    v->clear();
    v->reserve(samples);
  }
  missed_.clear();
  missed_.reserve(samples);
  late_.clear();
  late_.reserve(samples);
}

std::uint64_t LoopTiming::sampleDeadline(std::uint64_t t) const noexcept {
  // From t each time: the rounding of one period never accumulates.
  return t0_ + static_cast<std::uint64_t>(std::llround(static_cast<double>(t) * period_s_ * 1e9));
}

std::uint64_t LoopTiming::onSample(std::uint64_t t, std::uint64_t published_ns) noexcept {
  const std::uint64_t due = sampleDeadline(t);
  const std::uint64_t wake = published_ns > due ? published_ns - due : 0;
  pending_recorded_ = published_.size() < published_.capacity();
  if (pending_recorded_) {
    published_.push_back(published_ns);
    latency_.push_back(kNoLatency);
    wake_.push_back(wake);
    missed_.push_back(false);
    late_.push_back(wake > budget_ns_);
  }
  ++since_window_;
  pending_published_ = published_ns;
  pending_apply_ = std::max(due, published_ns) + budget_ns_;
  pending_ = true;
  return pending_apply_;
}

bool LoopTiming::onApply(std::optional<std::uint64_t> arrival_ns, bool held) noexcept {
  if (!pending_) return false;
  pending_ = false;
  const bool miss = !held || !arrival_ns || *arrival_ns > pending_apply_;
  if (pending_recorded_) {
    if (arrival_ns)
      latency_.back() = *arrival_ns > pending_published_ ? *arrival_ns - pending_published_ : 0;
    missed_.back() = miss;
  }
  return miss;
}

void LoopTiming::onLateArrival(std::uint64_t t, std::uint64_t arrival_ns) noexcept {
  if (t >= latency_.size() || latency_[t] != kNoLatency || !missed_[t]) return;
  latency_[t] = arrival_ns > published_[t] ? arrival_ns - published_[t] : 0;
}

bool LoopTiming::takeWindowDue() noexcept {
  if (since_window_ < window_) return false;
  since_window_ = 0;
  return true;
}

LoopStats LoopTiming::stats(std::size_t from, std::size_t to,
                            std::vector<std::uint64_t>& scratch) const noexcept {
  LoopStats s;
  if (from >= to) return s;
  s.first_ns = published_[from];
  s.last_ns = published_[to - 1];
  s.samples = static_cast<std::uint32_t>(to - from);
  if (s.samples >= 2 && s.last_ns > s.first_ns)
    s.rate_hz = static_cast<double>(s.samples - 1) /
                (static_cast<double>(s.last_ns - s.first_ns) * 1e-9);
  scratch.clear();
  std::uint32_t run = 0;
  for (std::size_t i = from; i < to; ++i) {
    if (latency_[i] != kNoLatency) scratch.push_back(latency_[i]);
    if (missed_[i]) {
      ++s.misses;
      s.longest_miss_run = std::max(s.longest_miss_run, ++run);
    } else {
      run = 0;
    }
    if (late_[i]) ++s.late_samples;
    s.wake_max_ns = std::max(s.wake_max_ns, wake_[i]);
  }
  s.answered = static_cast<std::uint32_t>(scratch.size());
  if (!scratch.empty()) {
    s.latency_max_ns = *std::max_element(scratch.begin(), scratch.end());
    s.latency_p99_ns = nearestRankPercentile(scratch, 99.0);
    s.latency_p90_ns = nearestRankPercentile(scratch, 90.0);
    s.latency_p50_ns = nearestRankPercentile(scratch, 50.0);
  }
  return s;
}

LoopStats LoopTiming::window() const noexcept {
  const std::size_t to = published_.size();
  const std::size_t from = to > window_ ? to - window_ : 0;
  return stats(from, to, scratch_);
}

LoopStats LoopTiming::trial() const {
  std::vector<std::uint64_t> scratch;
  scratch.reserve(published_.size());
  return stats(0, published_.size(), scratch);
}

}  // namespace flexarm::plant
