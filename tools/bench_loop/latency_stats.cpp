#include "bench_loop/latency_stats.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "plant/loop_timing.hpp"

namespace flexarm::bench {

LatencySummary summarize(const std::vector<std::int64_t>& latencies_ns) {
  LatencySummary s;
  std::vector<std::uint64_t> v;
  v.reserve(latencies_ns.size());
  for (std::int64_t x : latencies_ns) {
    if (x < 0)
      ++s.lost;
    else
      v.push_back(static_cast<std::uint64_t>(x));
  }
  s.samples = v.size();
  if (v.empty()) return s;
  const auto us = [](std::uint64_t ns) { return static_cast<double>(ns) * 1e-3; };
  s.max_us = us(*std::max_element(v.begin(), v.end()));
  s.p99_us = us(plant::nearestRankPercentile(v, 99.0));
  s.p90_us = us(plant::nearestRankPercentile(v, 90.0));
  s.p50_us = us(plant::nearestRankPercentile(v, 50.0));
  return s;
}

LoopLog readLatencyLog(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open the latency log '" + path + "'");
  LoopLog log;
  std::string line;
  std::size_t number = 0;
  long long current_trial = -1;
  bool any = false;
  std::size_t run = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty() || line.rfind("trial,", 0) == 0) continue;  // header (one per file)
    std::istringstream fields(line);
    long long v[6];
    char comma = 0;
    bool ok = static_cast<bool>(fields >> v[0]);
    for (int i = 1; ok && i < 6; ++i)
      ok = static_cast<bool>(fields >> comma >> v[i]) && comma == ',';
    if (!ok || !(fields >> std::ws).eof())
      throw std::runtime_error(path + ":" + std::to_string(number) +
                               ": expected six integers trial,index,published_ns,latency_ns,"
                               "missed,wake_ns, got '" + line + "'");
    if (!any || v[0] != current_trial) {
      current_trial = v[0];
      any = true;
      ++log.trials;
      run = 0;
    }
    log.wake_max_ns = std::max(log.wake_max_ns, static_cast<std::uint64_t>(std::max(0LL, v[5])));
    const bool missed = v[4] != 0;
    if (v[3] < 0 && !missed) continue;  // sample N: no command belongs to it
    ++log.commanded;
    log.latency_ns.push_back(v[3]);
    if (missed) {
      ++log.misses;
      log.longest_miss_run = std::max(log.longest_miss_run, ++run);
    } else {
      run = 0;
    }
  }
  return log;
}

}  // namespace flexarm::bench
