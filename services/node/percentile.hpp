#pragma once
// The nearest-rank percentile of a set of values (latencies, lags), shared by the services
// that report their timing: the realtime plant (plant/loop_timing.hpp) and the recorder.
// Header-only, without DDS: the DDS-free service cores use it too.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace flexarm::node {

// The nearest-rank p-th percentile (0 < p <= 100) of `values`: the sample of rank
// ceil(p n / 100) (1-based), the smallest value with at least p % of the values at or below
// it. Reorders `values` (nth_element). 0 for an empty vector. Never throws.
inline std::uint64_t nearestRankPercentile(std::vector<std::uint64_t>& values, double p) noexcept {
  if (values.empty()) return 0;
  const auto n = static_cast<double>(values.size());
  auto rank = static_cast<std::size_t>(std::ceil(p / 100.0 * n));
  rank = std::clamp<std::size_t>(rank, 1, values.size());
  auto nth = values.begin() + static_cast<std::ptrdiff_t>(rank - 1);
  std::nth_element(values.begin(), nth, values.end());
  return *nth;
}

}  // namespace flexarm::node
