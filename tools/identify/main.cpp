// flexarm-identify: the grey-box estimate of report §3 from a record, offline.
//
//   flexarm-identify (--data FILE.csv | --db run.db [--plant-id P]) [--config FILE]
//                    [--out model.yaml] [--json]
//
// --data: a CSV with the header t,u,theta_m (seconds, volts, radians; common/identification/
// io_data.hpp). --db: the identification trial (trial -1) of a run's database, as the recorder
// stored it (applied input and motor angle). The config gives the start of the estimate
// (model x identification.initial_guess_scale, Jm and r fixed) and identification.focus.
// Prints the estimates with their standard deviations, the validation fit and the residual
// tests (--json: one JSON object instead, keys Ja, k, b, f, ktau, std, fit_percent and more:
// services/identifier/identification_report.hpp). --out writes the estimated model: section.
// Exit status: 0 estimated, 1 the estimate did not converge or failed, 2 bad arguments,
// config or data (the message names the line and the reason).
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "cli/load_config.hpp"
#include "config/experiment_config.hpp"
#include "identification/io_data.hpp"
#include "identifier/identification_report.hpp"
#include "recorder_db/run_database.hpp"

namespace {

// The identification trial of `plant` in a run database: u(t) applied and theta_m(t),
// t = 0 .. n-1, n the number of applied inputs. Throws std::runtime_error naming what is missing.
flexarm::IdentificationData readDatabase(const std::string& path, std::uint32_t plant,
                                         double fallback_T) {
  if (!std::filesystem::is_regular_file(path)) throw std::runtime_error(path + ": no such file");
  flexarm::recorder_db::RunDatabase db(path);
  const auto inputs = db.applied_input_rows(plant, flexarm::kIdentificationTrial);
  const auto sensors = db.sensor_rows(plant, flexarm::kIdentificationTrial);
  if (inputs.empty()) {
    throw std::runtime_error(path + ": no identification trial (trial -1) of plant " +
                             std::to_string(plant) + " (run the identification first)");
  }
  const std::size_t n = inputs.size();
  if (sensors.size() < n) {
    throw std::runtime_error(path + ": the identification trial has " + std::to_string(n) +
                             " inputs but " + std::to_string(sensors.size()) + " sensor samples");
  }
  flexarm::IdentificationData d;
  d.u.resize(static_cast<Eigen::Index>(n));
  d.y.resize(static_cast<Eigen::Index>(n));
  for (std::size_t t = 0; t < n; ++t) {
    if (inputs[t].idx != t || sensors[t].idx != t) {
      throw std::runtime_error(path + ": the identification trial misses sample " +
                               std::to_string(t));
    }
    d.u(static_cast<Eigen::Index>(t)) = inputs[t].u;
    d.y(static_cast<Eigen::Index>(t)) = sensors[t].theta_m;
  }
  const std::optional<std::string> T = db.meta("sample_time");
  d.T = T ? std::stod(*T) : fallback_T;
  return d;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"flexarm-identify: grey-box estimate of Ja, k, b, f, ktau from a record"};
  std::string data_path, db_path, config_path = FLEXARM_DEFAULT_CONFIG, out_path;
  std::uint32_t plant = 0;
  bool json = false;
  auto* data_opt = app.add_option("--data", data_path, "CSV record with header t,u,theta_m");
  auto* db_opt = app.add_option("--db", db_path, "a run's database (its identification trial)");
  data_opt->excludes(db_opt);
  app.add_option("--plant-id", plant, "plant of the database record")->capture_default_str();
  app.add_option("--config", config_path, "experiment YAML")->capture_default_str();
  app.add_option("--out", out_path, "write the estimated model: section (YAML) here");
  app.add_flag("--json", json, "print the results as one JSON object");
  try {
    app.parse(argc, argv);
    if (data_path.empty() && db_path.empty()) throw CLI::RequiredError("--data or --db");
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }

  flexarm::ExperimentConfig cfg;
  if (!flexarm::cli::loadConfigOrReport(config_path, cfg)) return 2;
  flexarm::IdentificationData record;
  try {
    record = data_path.empty() ? readDatabase(db_path, plant, cfg.sample_time)
                               : flexarm::readIdentificationCsv(data_path);
    record.validate();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "flexarm-identify: %s\n", e.what());
    return 2;
  }

  const flexarm::FlexibleJointParams start = flexarm::identifier::initialGuess(cfg);
  flexarm::IdentificationResult r;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    r = flexarm::identifier::identify(cfg, record);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "flexarm-identify: estimation failed: %s\n", e.what());
    return 1;
  }
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (json) {
    std::printf("%s\n", flexarm::identifier::toJson(r, start, elapsed).dump(2).c_str());
  } else {
    std::printf("%s", flexarm::identifier::formatReport(r, start, nullptr, elapsed).c_str());
  }
  if (!out_path.empty()) {
    char fit[64];
    std::snprintf(fit, sizeof fit, "%.2f", r.validation.fit_percent);
    std::ofstream out(out_path);
    out << flexarm::identifier::modelYaml(
        r.estimate.model.params, "Identified by flexarm-identify from " +
                                     (data_path.empty() ? db_path : data_path) + " (" +
                                     std::to_string(record.size()) + " samples, focus " +
                                     cfg.identification.focus + "); validation fit " + fit + " %.");
    if (!out) {
      std::fprintf(stderr, "flexarm-identify: cannot write %s\n", out_path.c_str());
      return 1;
    }
    if (!json) std::printf("model written to %s\n", out_path.c_str());
  }
  return r.estimate.converged ? 0 : 1;
}
