// flexarm-controller: the LQG feedback plus ILC feed-forward of one plant, or of several in one
// process (--plant-ids, node::runRigService) (protocol step 5).
#include <CLI/CLI.hpp>

#include "controller/controller_node.hpp"
#include "node/realtime.hpp"
#include "node/service_options.hpp"

int main(int argc, char** argv) {
  double stale_timeout = -1.0;  // < 0: the config's controller.stale_timeout
  std::string answer = "listener";
  int rt_priority = 0;
  return flexarm::node::runRigService(
      argc, argv, "controller",
      [&](CLI::App& app) {
        app.add_option("--stale-timeout", stale_timeout,
                       "seconds without sensor data before a 0 V command; 0: never "
                       "(default: the config's controller.stale_timeout)")
            ->check(CLI::NonNegativeNumber);
        app.add_option("--answer", answer,
                       "where a sensor sample is answered: listener (in the DDS listener "
                       "thread, fastest) or loop (handed to the service's loop thread)")
            ->check(CLI::IsMember({"listener", "loop"}))
            ->capture_default_str();
        app.add_option("--rt-priority", rt_priority,
                       "SCHED_FIFO priority of the process (1 .. 99), set with mlockall before "
                       "DDS starts; 0: default policy. Refused: a warning, and on")
            ->check(CLI::Range(0, 99))
            ->capture_default_str();
      },
      [&](const flexarm::node::ServiceOptions& opts) {
        // Before the participant exists, so that Fast DDS's threads inherit the policy.
        flexarm::node::enterRealtime(rt_priority, "controller");
        flexarm::ExperimentConfig cfg = opts.config;
        if (stale_timeout >= 0.0) cfg.controller.stale_timeout = stale_timeout;
        flexarm::controller::ControllerNode node(
            opts, cfg,
            answer == "loop" ? flexarm::controller::AnswerIn::kLoop
                             : flexarm::controller::AnswerIn::kListener);
        return node.run();
      });
}
