// What the identification costs (part of flexarm-bench; tools/lab bench --filter Identify):
//
//   BM_IdentifyFlexibleJoint/S/F   identifyFlexibleJoint (common/identification) on S seconds of
//                                  the simulated rig's open-loop PRBS record at T = 0.016 s (the
//                                  paper.yaml experiment: +-3 V, change probability 0.1, default
//                                  imperfections), started 50 % off the true parameters;
//                                  F = 0 focus prediction, 1 focus simulation.
// Counters: iterations of the minimiser, fit_percent on the validation half.
#include <benchmark/benchmark.h>

#include <map>

#include "config/experiment_config.hpp"
#include "identification/identify_flexible_joint.hpp"
#include "identification/prbs_signal.hpp"
#include "model/rig_simulator.hpp"

namespace {

const flexarm::IdentificationData& record(int seconds) {
  static std::map<int, flexarm::IdentificationData> cache;
  auto it = cache.find(seconds);
  if (it != cache.end()) return it->second;
  const flexarm::ExperimentConfig cfg;
  flexarm::RigSimulator sim(cfg.simulator, cfg.sample_time);
  sim.reset(flexarm::kIdentificationTrial);
  flexarm::PrbsSignal prbs(flexarm::PrbsSpec{cfg.identification.amplitude,
                                             cfg.identification.change_probability,
                                             cfg.identification.seed});
  const int n = static_cast<int>(seconds / cfg.sample_time);
  flexarm::IdentificationData d;
  d.T = cfg.sample_time;
  d.u.resize(n);
  d.y.resize(n);
  for (int t = 0; t < n; ++t) {
    d.y(t) = sim.measure().theta_m;
    d.u(t) = sim.apply(prbs.next());
  }
  return cache.emplace(seconds, std::move(d)).first->second;
}

void BM_IdentifyFlexibleJoint(benchmark::State& state) {
  const flexarm::IdentificationData& d = record(static_cast<int>(state.range(0)));
  flexarm::FlexibleJointParams start;
  start.Ja *= 1.5;
  start.k *= 1.5;
  start.b *= 1.5;
  start.f *= 1.5;
  start.ktau *= 1.5;
  flexarm::IdentificationOptions options;
  options.pem.focus =
      state.range(1) == 0 ? flexarm::PemFocus::kPrediction : flexarm::PemFocus::kSimulation;
  flexarm::IdentificationResult r;
  for (auto _ : state) {
    r = flexarm::identifyFlexibleJoint(d, start, options);
    benchmark::DoNotOptimize(r.estimate.cost);
  }
  state.counters["iterations"] = r.estimate.iterations;
  state.counters["fit_percent"] = r.validation.fit_percent;
}

}  // namespace

BENCHMARK(BM_IdentifyFlexibleJoint)
    ->Args({50, 0})
    ->Args({100, 0})
    ->Args({200, 0})
    ->Args({100, 1})
    ->Unit(benchmark::kMillisecond);
