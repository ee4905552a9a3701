// flexarm-learner: the ILC update of one plant or many (protocol step 7).
//   flexarm-learner [common options] [--plant-ids LIST | --all-plants] [--state-dir DIR]
//                   [--plant-config P=FILE ...]
// LIST: plant ids and ranges, e.g. 0,1,2 or 0-31; without either option (or a --plant-config)
// the learner serves --plant-id. --plant-config: plant P's ILC is designed on FILE.
#include <spdlog/spdlog.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "learner/learner_node.hpp"

int main(int argc, char** argv) {
  std::string plant_ids;
  bool all_plants = false;
  std::string state_dir;
  std::vector<std::string> plant_configs;
  return flexarm::node::runService(
      argc, argv, "learner",
      [&](CLI::App& app) {
        app.add_option("--plant-ids", plant_ids,
                       "serve these plants, e.g. 0,1,2 or 0-31 (default: --plant-id)");
        app.add_flag("--all-plants", all_plants,
                     "serve every plant id seen on status, trial_control or the trial records");
        app.add_option("--state-dir", state_dir,
                       "keep (k, U_k) of each plant here and resume from it when restarted");
        app.add_option("--plant-config", plant_configs,
                       "P=FILE: plant P learns with an ILC designed on FILE (its own identified "
                       "model) instead of --config; P is served (repeatable)");
      },
      [&](const flexarm::node::ServiceOptions& options) {
        flexarm::learner::PlantSelection plants;
        plants.all = all_plants;
        plants.state_dir = state_dir;
        try {
          if (!plant_ids.empty()) plants.ids = flexarm::learner::parsePlantIds(plant_ids);
          for (const std::string& text : plant_configs)
            plants.configs.insert(flexarm::learner::parsePlantConfig(text));
        } catch (const std::invalid_argument& e) {
          spdlog::error("{}", e.what());
          return 2;
        }
        if (plant_ids.empty() && !all_plants && plants.configs.empty())
          plants.ids = {options.plant_id};
        flexarm::learner::LearnerNode node(options, plants);
        return node.run();
      });
}
