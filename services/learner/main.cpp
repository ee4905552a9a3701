// flexarm-learner: the ILC update of one plant or many (protocol step 7).
//   flexarm-learner [common options] [--plant-ids LIST | --all-plants] [--state-dir DIR]
// LIST: plant ids and ranges, e.g. 0,1,2 or 0-31; without either option the learner serves
// --plant-id.
#include <spdlog/spdlog.h>

#include <stdexcept>
#include <string>

#include "learner/learner_node.hpp"

int main(int argc, char** argv) {
  std::string plant_ids;
  bool all_plants = false;
  std::string state_dir;
  return flexarm::node::runService(
      argc, argv, "learner",
      [&](CLI::App& app) {
        app.add_option("--plant-ids", plant_ids,
                       "serve these plants, e.g. 0,1,2 or 0-31 (default: --plant-id)");
        app.add_flag("--all-plants", all_plants,
                     "serve every plant id seen on status, trial_control or the trial records");
        app.add_option("--state-dir", state_dir,
                       "keep (k, U_k) of each plant here and resume from it when restarted");
      },
      [&](const flexarm::node::ServiceOptions& options) {
        flexarm::learner::PlantSelection plants;
        plants.all = all_plants;
        plants.state_dir = state_dir;
        if (!plant_ids.empty()) {
          try {
            plants.ids = flexarm::learner::parsePlantIds(plant_ids);
          } catch (const std::invalid_argument& e) {
            spdlog::error("{}", e.what());
            return 2;
          }
        } else if (!all_plants) {
          plants.ids = {options.plant_id};
        }
        flexarm::learner::LearnerNode node(options, plants);
        return node.run();
      });
}
