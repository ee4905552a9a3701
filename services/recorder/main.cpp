// flexarm-recorder: every sample of one plant's run, or of several plants' (a lab of many
// rigs), into one SQLite file (protocol step 8).
//   flexarm-recorder --db PATH [--iterations K] [--plant-ids LIST] [common options]
// LIST: plant ids and ranges, e.g. 0,1,2 or 0-31; without it the recorder serves --plant-id.
#include <spdlog/spdlog.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "protocol/plant_ids.hpp"
#include "recorder/recorder_node.hpp"

int main(int argc, char** argv) {
  std::string db_path;
  int iterations = -1;
  std::string plant_ids;
  return flexarm::node::runService(
      argc, argv, "recorder",
      [&](CLI::App& app) {
        app.add_option("--db", db_path, "SQLite file of this run (created if missing)")->required();
        app.add_option("--iterations", iterations,
                       "learning trials K of the run: trials 0 .. K are recorded (default: "
                       "ilc.iterations of the config; give the supervisor's --iterations)")
            ->check(CLI::NonNegativeNumber);
        app.add_option("--plant-ids", plant_ids,
                       "record these plants, e.g. 0,1,2 or 0-31 (default: --plant-id)");
      },
      [&](const flexarm::node::ServiceOptions& options) {
        std::vector<std::uint32_t> plants;
        if (!plant_ids.empty()) {
          try {
            plants = flexarm::protocol::parsePlantIds(plant_ids);
          } catch (const std::invalid_argument& e) {
            spdlog::error("{}", e.what());
            return 2;
          }
        }
        flexarm::recorder::RecorderNode node(options, db_path, iterations, plants);
        return node.run();
      });
}
