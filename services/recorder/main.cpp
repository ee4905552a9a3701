// flexarm-recorder: every sample of one plant's run into one SQLite file (protocol step 8).
//   flexarm-recorder --db PATH [common options]
#include <string>

#include "recorder/recorder_node.hpp"

int main(int argc, char** argv) {
  std::string db_path;
  return flexarm::node::runService(
      argc, argv, "recorder",
      [&db_path](CLI::App& app) {
        app.add_option("--db", db_path, "SQLite file of this run (created if missing)")
            ->required();
      },
      [&db_path](const flexarm::node::ServiceOptions& options) {
        flexarm::recorder::RecorderNode node(options, db_path);
        return node.run();
      });
}
