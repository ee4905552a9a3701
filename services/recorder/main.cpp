// flexarm-recorder: every sample of one plant's run, or of several plants' (a lab of many
// rigs), into one SQLite file (protocol step 8).
//   flexarm-recorder --db PATH [--iterations K] [--plant-ids LIST]
//                    [--mcap-compression zstd|lz4|none] [--no-mcap] [common options]
// LIST: plant ids and ranges, e.g. 0,1,2 or 0-31; without it the recorder serves --plant-id.
// Beside the database it writes every topic to run.mcap (run.1.mcap, ... when that exists;
// recorder_node.hpp), unless --no-mcap.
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
  std::string mcap_compression = "zstd";
  bool no_mcap = false;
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
        app.add_option("--mcap-compression", mcap_compression,
                       "compression of the MCAP file's chunks (<db stem>.mcap beside --db)")
            ->check(CLI::IsMember({"zstd", "lz4", "none"}))
            ->capture_default_str();
        app.add_flag("--no-mcap", no_mcap, "write no MCAP file beside the database");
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
        flexarm::recorder::McapSettings mcap;
        mcap.enabled = !no_mcap;
        mcap.compression = flexarm::recorder::parseMcapCompression(mcap_compression);
        flexarm::recorder::RecorderNode node(options, db_path, iterations, plants, mcap);
        return node.run();
      });
}
