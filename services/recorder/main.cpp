// flexarm-recorder: every sample of one plant's run into one SQLite file (protocol step 8).
//   flexarm-recorder --db PATH [--iterations K] [common options]
#include <string>

#include "recorder/recorder_node.hpp"

int main(int argc, char** argv) {
  std::string db_path;
  int iterations = -1;
  return flexarm::node::runService(
      argc, argv, "recorder",
      [&db_path, &iterations](CLI::App& app) {
        app.add_option("--db", db_path, "SQLite file of this run (created if missing)")
            ->required();
        app.add_option("--iterations", iterations,
                       "learning trials K of the run: trials 0 .. K are recorded (default: "
                       "ilc.iterations of the config; give the supervisor's --iterations)")
            ->check(CLI::NonNegativeNumber);
      },
      [&db_path, &iterations](const flexarm::node::ServiceOptions& options) {
        flexarm::recorder::RecorderNode node(options, db_path, iterations);
        return node.run();
      });
}
