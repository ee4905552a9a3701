// flexarm-bench: what each learning law's update costs (the norm-optimal one lifted and by
// Riccati, the heuristic and the gradient laws), and the learner serving many plants. Run by
// `tools/lab bench [--filter REGEX] [--json]`; every benchmark runs on one thread.
//
//   BM_LiftedSetup/N, BM_LiftedUpdate/N     LiftedIlc (Q and L, N x N), N = 375 .. 4000
//   BM_RiccatiSetup/N, BM_RiccatiUpdate/N   RiccatiIlc (time-varying recursion), N = 375 .. 1e6
//   BM_HeuristicUpdate/N                    HeuristicIlc (zero-phase Q filter, gain and lead
//                                           of the default config), N = 375 .. 1e6
//   BM_GradientUpdate/N                     GradientIlc (one reverse-time simulation; its
//                                           set-up, the Arnoldi estimate of the step, is not
//                                           timed), N = 375 .. 1e6
//   BM_ConstrainedUpdate/N                  ConstrainedIlc with its input limit binding (80 % of
//                                           what the unconstrained update applies): one whole
//                                           update, its dual iterations counted (iterations),
//                                           N = 375 .. 1e5
//   BM_LearnerUpdate/P                      LearnerCore, P plants at the paper's N = 375: the
//                                           records of one trial of every plant -> P inputs
// Counters: solver_MB (bytes the solver holds), peak_rss_MB (the process's peak resident set
// while the benchmark ran, from VmHWM after resetting it through /proc/self/clear_refs;
// includes the program's own few MB and the benchmark's inputs), updates_per_s for the learner.
#include <benchmark/benchmark.h>
#include <malloc.h>

#include <Eigen/Dense>
#include <cmath>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "config/experiment_config.hpp"
#include "config/experiment_design.hpp"
#include "control/closed_loop.hpp"
#include "ilc/constrained_ilc.hpp"
#include "ilc/gradient_ilc.hpp"
#include "ilc/heuristic_ilc.hpp"
#include "ilc/lifted_ilc.hpp"
#include "ilc/model_free_ilc.hpp"
#include "ilc/riccati_ilc.hpp"
#include "ilc/trial_channel.hpp"
#include "learner/learner_core.hpp"

namespace {

using flexarm::ClosedLoop;
using flexarm::ExperimentConfig;

// The report's closed loop (T = 0.016 s); trials of any length N run on it.
const ClosedLoop& closedLoop() {
  static const ClosedLoop cl = [] {
    const ExperimentConfig cfg;
    return flexarm::composeClosedLoop(cfg.model, cfg.sample_time,
                                      flexarm::designLqg(cfg.model, cfg.sample_time, cfg.lqg));
  }();
  return cl;
}

flexarm::IlcWeights paperWeights() {
  const ExperimentConfig cfg;
  flexarm::IlcWeights w;
  w.lambda = cfg.ilc.lambda;
  w.rho = cfg.ilc.rho;
  return w;
}

// Peak resident set since the last reset, in MB; -1 when /proc does not offer it. The reset
// first hands the memory freed by earlier benchmarks back to the system, so that the peak is
// this benchmark's.
void resetPeakRss() {
  malloc_trim(0);
  std::ofstream("/proc/self/clear_refs") << "5";
}
double peakRssMB() {
  std::ifstream in("/proc/self/status");
  std::string key;
  while (in >> key) {
    if (key == "VmHWM:") {
      double kb = 0.0;
      in >> kb;
      return kb / 1024.0;
    }
    in.ignore(4096, '\n');
  }
  return -1.0;
}

void memoryCounters(benchmark::State& state, std::size_t solver_bytes) {
  state.counters["solver_MB"] = static_cast<double>(solver_bytes) / (1024.0 * 1024.0);
  state.counters["peak_rss_MB"] = peakRssMB();
}

Eigen::VectorXd signal(Eigen::Index N, double a, double b) {
  Eigen::VectorXd v(N);
  for (Eigen::Index t = 0; t < N; ++t) v(t) = 0.01 * std::cos(a * t) + 0.002 * std::sin(b * t);
  return v;
}

Eigen::MatrixXd liftedTu(int N) {
  const ClosedLoop& cl = closedLoop();
  return flexarm::lowerToeplitz(flexarm::impulseResponse(cl.A, cl.B_ilc, cl.C_arm, N));
}

void BM_LiftedSetup(benchmark::State& state) {
  const int N = static_cast<int>(state.range(0));
  const Eigen::MatrixXd Tu = liftedTu(N);
  const flexarm::IlcWeights w = paperWeights();
  resetPeakRss();
  std::size_t bytes = 0;
  for (auto _ : state) {
    const flexarm::LiftedIlc ilc(Tu, w);
    bytes = ilc.memoryBytes();
    benchmark::DoNotOptimize(ilc.Q().data());
  }
  memoryCounters(state, bytes);
}

// U(k+1) of one law's updater (LiftedIlc, RiccatiIlc, HeuristicIlc, GradientIlc) over N
// samples: the same U and E for all, so their times compare.
template <class Ilc>
void timeUpdates(benchmark::State& state, const Ilc& ilc, int N) {
  const Eigen::VectorXd U = signal(N, 0.03, 0.7), E = signal(N, 0.05, 1.1);
  resetPeakRss();
  for (auto _ : state) {
    Eigen::VectorXd next = ilc.update(U, E);
    benchmark::DoNotOptimize(next.data());
  }
  memoryCounters(state, ilc.memoryBytes());
}

void BM_LiftedUpdate(benchmark::State& state) {
  const int N = static_cast<int>(state.range(0));
  timeUpdates(state, flexarm::LiftedIlc(liftedTu(N), paperWeights()), N);
}

void BM_RiccatiSetup(benchmark::State& state) {
  const int N = static_cast<int>(state.range(0));
  const ClosedLoop& cl = closedLoop();
  const flexarm::IlcWeights w = paperWeights();
  resetPeakRss();
  std::size_t bytes = 0;
  for (auto _ : state) {
    const flexarm::RiccatiIlc ilc(cl.A, cl.B_ilc, cl.C_arm, N, w);
    bytes = ilc.memoryBytes();
    benchmark::DoNotOptimize(bytes);
  }
  memoryCounters(state, bytes);
}

void BM_RiccatiUpdate(benchmark::State& state) {
  const int N = static_cast<int>(state.range(0));
  const ClosedLoop& cl = closedLoop();
  timeUpdates(state, flexarm::RiccatiIlc(cl.A, cl.B_ilc, cl.C_arm, N, paperWeights()), N);
}

void BM_HeuristicUpdate(benchmark::State& state) {
  const int N = static_cast<int>(state.range(0));
  const ExperimentConfig cfg;
  timeUpdates(state, flexarm::HeuristicIlc(N, cfg.sample_time, cfg.ilc.heuristic), N);
}

void BM_GradientUpdate(benchmark::State& state) {
  const int N = static_cast<int>(state.range(0));
  const ExperimentConfig cfg;
  const ClosedLoop& cl = closedLoop();
  timeUpdates(state,
              flexarm::GradientIlc(flexarm::TrialChannel::fromClosedLoop(cl, cl.C_arm, N),
                                   paperWeights(), cfg.ilc.gradient),
              N);
}

// The constrained law on the report's closed loop over N samples, U = 0 and E a smooth error
// whose unconstrained update applies max|v| = V: the limit at 0.8 V binds.
void BM_ConstrainedUpdate(benchmark::State& state) {
  const int N = static_cast<int>(state.range(0));
  const ClosedLoop& cl = closedLoop();
  const ExperimentConfig cfg;
  const flexarm::LqgDesign lqg = flexarm::designLqg(cfg.model, cfg.sample_time, cfg.lqg);
  auto criterion =
      std::make_shared<const flexarm::RiccatiIlc>(cl.A, cl.B_ilc, cl.C_arm, N, paperWeights());
  const flexarm::AppliedInputModel applied =
      flexarm::appliedInputModel(cl, lqg, Eigen::VectorXd::Zero(N));
  const Eigen::VectorXd U = Eigen::VectorXd::Zero(N), E = signal(N, 0.05, 1.1);
  const flexarm::ConstrainedIlc free_law(criterion, applied, flexarm::ActuatorLimits{1e6, 1e6}, {});
  const double v_free = free_law.solve({U, E, Eigen::VectorXd(), {}}).applied.cwiseAbs().maxCoeff();
  const flexarm::ConstrainedIlc law(criterion, applied,
                                    flexarm::ActuatorLimits{0.8 * v_free / 0.97, 1e6}, {});
  resetPeakRss();
  int iterations = 0;
  bool converged = true;
  for (auto _ : state) {
    const flexarm::ConstrainedIlc::Solution s = law.solve({U, E, Eigen::VectorXd(), {}});
    iterations = s.iterations;
    converged = converged && s.converged;
    benchmark::DoNotOptimize(s.U.data());
  }
  if (!converged) state.SkipWithError("the dual method did not converge");
  state.counters["iterations"] = iterations;
  memoryCounters(state, law.memoryBytes());
}

// The model-free law's work per learning iteration: the adjoint trial's input from trial k
// (U + alpha J E) and, from the adjoint trial's error, U(k+1). No model: O(N), a few passes.
void BM_ModelFreeUpdate(benchmark::State& state) {
  const int N = static_cast<int>(state.range(0));
  flexarm::ModelFreeIlcSettings s;
  s.step = 144.5;
  const flexarm::ModelFreeIlc law(N, s);
  flexarm::TrialData trial{signal(N, 0.03, 0.7), signal(N, 0.05, 1.1), {}, signal(N, 0.04, 0.9)};
  resetPeakRss();
  for (auto _ : state) {
    Eigen::VectorXd probe = law.adjointInput(trial);
    Eigen::VectorXd next = law.next(trial);
    benchmark::DoNotOptimize(probe.data());
    benchmark::DoNotOptimize(next.data());
  }
  memoryCounters(state, law.memoryBytes());
}

// One round: PlantTrial k and EstimateTrial k of every plant, in turn, each pair giving
// U(k+1) (the estimate equals the reference, so the inputs stay within u_max forever).
void BM_LearnerUpdate(benchmark::State& state) {
  const auto plants = static_cast<std::uint32_t>(state.range(0));
  const ExperimentConfig cfg;  // the paper's set-up, ilc.solver riccati
  flexarm::learner::LearnerCore core(cfg);
  const int N = core.samples();
  const flexarm::SCurve ref = flexarm::sampleSCurve(cfg.reference, cfg.sample_time);
  const std::vector<double> angle(ref.angle.data(), ref.angle.data() + ref.angle.size());
  std::vector<ilc::PlantTrial> trials(plants);
  std::vector<ilc::EstimateTrial> estimates(plants);
  for (std::uint32_t p = 0; p < plants; ++p) {
    core.initialInput(p);
    ilc::PlantTrial& t = trials[p];
    t.plant_id(p);
    t.attempt(1);
    t.outcome(ilc::TRIAL_COMPLETED);
    t.theta_m(std::vector<double>(angle.size(), 0.0));
    t.arm_acc(std::vector<double>(angle.size(), 0.0));
    t.theta_a_encoder(angle);
    t.u(std::vector<double>(static_cast<std::size_t>(N), 0.0));
    ilc::EstimateTrial& e = estimates[p];
    e.plant_id(p);
    e.attempt(1);
    e.estimator("accelerometer");
    e.theta_a_hat(angle);
  }
  resetPeakRss();
  std::int64_t updated = 0;
  for (auto _ : state) {
    for (std::uint32_t p = 0; p < plants; ++p) {
      const std::int32_t k = core.iteration(p);
      trials[p].trial(k);
      estimates[p].trial(k);
      core.onPlantTrial(trials[p]);
      const flexarm::learner::Outcome out = core.onEstimateTrial(estimates[p]);
      updated += out.disposition == flexarm::learner::Disposition::kUpdated ? 1 : 0;
    }
  }
  if (updated != static_cast<std::int64_t>(state.iterations()) * plants)
    state.SkipWithError("an update was refused");
  state.counters["updates_per_s"] = benchmark::Counter(
      static_cast<double>(plants), benchmark::Counter::kIsIterationInvariantRate);
  memoryCounters(state, core.law().memoryBytes());
}

}  // namespace

// The trial lengths N benchmarked: the lifted solver's dense N x N matrices stop at 4000, the
// O(N) updates (Riccati, heuristic, gradient) go on to a million samples.
void liftedSizes(benchmark::internal::Benchmark* b) {
  for (int n : {375, 1000, 2000, 4000}) b->Arg(n);
  b->Unit(benchmark::kMillisecond);
}
void linearSizes(benchmark::internal::Benchmark* b) {
  for (int n : {375, 1000, 2000, 4000, 10000, 100000, 1000000}) b->Arg(n);
  b->Unit(benchmark::kMillisecond);
}

BENCHMARK(BM_LiftedSetup)->Apply(liftedSizes);
BENCHMARK(BM_LiftedUpdate)->Apply(liftedSizes);
BENCHMARK(BM_RiccatiSetup)->Apply(linearSizes);
BENCHMARK(BM_RiccatiUpdate)->Apply(linearSizes);
BENCHMARK(BM_HeuristicUpdate)->Apply(linearSizes);
BENCHMARK(BM_GradientUpdate)->Apply(linearSizes);
BENCHMARK(BM_ModelFreeUpdate)->Apply(linearSizes);
BENCHMARK(BM_ConstrainedUpdate)
    ->Arg(375)
    ->Arg(1000)
    ->Arg(2000)
    ->Arg(4000)
    ->Arg(10000)
    ->Arg(100000)
    ->Arg(1000000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LearnerUpdate)->Arg(1)->Arg(8)->Arg(32)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
