// flexarm-supervisor: sequences the experiment (trial 0 without ILC, then the learning trials) of
// one plant, or of each of several on its own (--plant-ids).
#include "node/service_options.hpp"
#include "supervisor/supervisor_node.hpp"

int main(int argc, char** argv) {
  int iterations = -1;
  int max_repeats = 3;
  double start_delay = 0.0;
  double ready_timeout = flexarm::supervisor::SupervisorSettings{}.ready_timeout;
  return flexarm::node::runRigService(
      argc, argv, "supervisor",
      [&](CLI::App& app) {
        app.add_option("--iterations", iterations, "learning trials (default: ilc.iterations)")
            ->check(CLI::NonNegativeNumber);
        app.add_option("--max-repeats", max_repeats, "repeats of a failed trial")
            ->check(CLI::NonNegativeNumber)
            ->capture_default_str();
        app.add_option("--start-delay", start_delay,
                       "seconds from all services up to trial 0 (discovery of late joiners)")
            ->check(CLI::NonNegativeNumber)
            ->capture_default_str();
        app.add_option("--ready-timeout", ready_timeout,
                       "seconds to wait for the services to be up, the plant READY and the "
                       "inputs in hand before a trial, before giving up")
            ->check(CLI::PositiveNumber)
            ->capture_default_str();
      },
      [&](const flexarm::node::ServiceOptions& o) {
        flexarm::supervisor::SupervisorSettings s;
        s.plant_id = o.plant_id;
        s.iterations = iterations >= 0 ? iterations : o.config.ilc.iterations;
        s.adjoint_trials = flexarm::hasAdjointTrials(o.config.ilc.law);
        s.samples = o.config.trialSamples();
        s.max_repeats = max_repeats;
        s.start_delay = start_delay;
        s.ready_timeout = ready_timeout;
        flexarm::supervisor::SupervisorNode node(o, s);
        return node.run();
      });
}
