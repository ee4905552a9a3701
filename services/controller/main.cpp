// flexarm-controller: the LQG feedback plus ILC feed-forward of one plant (protocol step 5).
#include <CLI/CLI.hpp>

#include "controller/controller_node.hpp"
#include "node/service_options.hpp"

int main(int argc, char** argv) {
  double stale_timeout = -1.0;  // < 0: the config's controller.stale_timeout
  return flexarm::node::runService(
      argc, argv, "controller",
      [&](CLI::App& app) {
        app.add_option("--stale-timeout", stale_timeout,
                       "seconds without sensor data before a 0 V command; 0: never "
                       "(default: the config's controller.stale_timeout)")
            ->check(CLI::NonNegativeNumber);
      },
      [&](const flexarm::node::ServiceOptions& opts) {
        flexarm::ExperimentConfig cfg = opts.config;
        if (stale_timeout >= 0.0) cfg.controller.stale_timeout = stale_timeout;
        flexarm::controller::ControllerNode node(opts, cfg);
        return node.run();
      });
}
