// flexarm-plant: the rig (simulated) and its trial state machine (protocol steps 1, 3, 4); several
// simulated rigs in one process with --plant-ids.
#include <CLI/CLI.hpp>

#include "node/service_options.hpp"
#include "plant/plant_node.hpp"

int main(int argc, char** argv) {
  flexarm::plant::PlantOptions options;
  return flexarm::node::runRigService(
      argc, argv, "plant", [&](CLI::App& app) { flexarm::plant::addPlantOptions(app, options); },
      [&](const flexarm::node::ServiceOptions& service) {
        return flexarm::plant::runPlant(service, options);
      });
}
