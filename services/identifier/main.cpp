// flexarm-identifier: the identification experiment of report §3 on the plant service (trial
// -1, a PRBS open loop or around u = u_prbs - kp theta_m), then the grey-box estimate.
#include <CLI/CLI.hpp>

#include "identifier/identifier_node.hpp"
#include "node/service_options.hpp"

int main(int argc, char** argv) {
  flexarm::identifier::IdentifierOptions options;
  return flexarm::node::runService(
      argc, argv, "identifier",
      [&](CLI::App& app) { flexarm::identifier::addIdentifierOptions(app, options); },
      [&](const flexarm::node::ServiceOptions& service) {
        return flexarm::identifier::runIdentifier(service, options);
      });
}
