#include "identifier/identifier_node.hpp"

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <fstream>

#include "dds/topics.hpp"
#include "identification/io_data.hpp"
#include "identifier/identification_report.hpp"

namespace flexarm::identifier {
namespace {

constexpr std::chrono::milliseconds kIdleWait{20};

double nowSeconds() { return static_cast<double>(node::monotonicNs()) * 1e-9; }

IdentifierSettings settingsFor(const node::ServiceOptions& service,
                               const IdentifierOptions& options) {
  IdentifierSettings s;
  s.plant_id = service.plant_id;
  s.wait_for_recorder = options.wait_for_recorder;
  s.max_repeats = options.max_repeats;
  return s;
}

void writeFile(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path);
}

}  // namespace

void addIdentifierOptions(CLI::App& app, IdentifierOptions& options) {
  app.add_option("--model-out", options.model_out,
                 "write the estimated model: section (YAML) to this file");
  app.add_option("--json-out", options.json_out, "write the results as one JSON object here");
  app.add_option("--csv-out", options.csv_out, "write the record (t,u,theta_m) as CSV here");
  app.add_flag("!--no-recorder", options.wait_for_recorder,
               "start without waiting for a recorder's status");
  app.add_flag("--experiment-done", options.experiment_done,
               "send EXPERIMENT_DONE at the end (the plant and the recorder exit)");
  app.add_option("--max-repeats", options.max_repeats, "repeats of an aborted trial")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
}

IdentifierNode::IdentifierNode(const node::ServiceOptions& service,
                               const IdentifierOptions& options)
    : service_(service),
      options_(options),
      core_(service.config, settingsFor(service, options)),
      participant_(service.ddsOptions()),
      notifier_(std::make_shared<dds::Notifier>()),
      control_(participant_, dds::topic::kTrialControl, dds::profile::kControlWriter),
      command_(participant_, dds::topic::kCommand, dds::profile::kLoopWriter),
      command_trial_(participant_, dds::topic::kCommandTrial, dds::profile::kTrialRecordWriter),
      log_(service.plant_id, static_cast<std::uint32_t>(core_.samples())),
      reporter_(participant_, ilc::ROLE_IDENTIFIER, service.plant_id),
      status_(participant_, dds::topic::kStatus, dds::profile::kStatusReader,
              dds::ReaderMode::Queue, notifier_),
      state_(participant_, dds::topic::kTrialState, dds::profile::kControlReader,
             dds::ReaderMode::Queue, notifier_),
      plant_trial_(participant_, dds::topic::kPlantTrial, dds::profile::kTrialReader,
                   dds::ReaderMode::Queue, notifier_),
      sensor_(participant_, dds::topic::kSensor, dds::profile::kLoopReader, dds::ReaderMode::Queue,
              notifier_) {}

void IdentifierNode::publish(const ilc::TrialControl& c) {
  if (!control_.write(c)) spdlog::error("could not publish trial control for trial {}", c.trial());
  reporter_.countOut();
}

void IdentifierNode::publish(const ilc::ActuatorCommand& c) {
  if (!command_.write(c)) spdlog::warn("command for index {} was not written", c.index());
  reporter_.countOut();
  log_.add(c);
}

int IdentifierNode::run() {
  reporter_.setReadyTrial(-1);
  while (!node::stopRequested()) {
    const std::uint64_t seen = notifier_->generation();
    for (const auto& m : status_.drain()) core_.onStatus(m);
    for (const auto& m : state_.drain()) core_.onTrialState(m);
    for (const auto& m : plant_trial_.drain()) {
      reporter_.countIn();
      if (auto r = core_.onPlantTrial(m)) reporter_.reject(*r);
    }
    for (const auto& m : sensor_.drain()) {
      reporter_.countIn();
      if (auto cmd = core_.onSensor(m, node::monotonicNs())) {
        publish(*cmd);
      } else if (core_.lastWasRejected()) {
        reporter_.reject(core_.lastRejection());
      }
    }
    if (auto stale = core_.staleCommand(node::monotonicNs())) {
      publish(*stale);
      spdlog::warn("no sensor sample within the stale timeout: command for index {} sent",
                   stale->index());
    }
    const IdentifierCore::Action a = core_.step(nowSeconds());
    for (const std::string& line : a.log) {
      std::printf("%s\n", line.c_str());
      std::fflush(stdout);
    }
    if (a.control) publish(*a.control);
    if (core_.done() || core_.failed()) break;
    reporter_.tick();
    notifier_->wait_for_change(seen, kIdleWait);
  }
  int code = 1;
  if (core_.done()) {
    if (std::optional<ilc::CommandTrial> record =
            log_.take(kIdentificationTrial, core_.attempt())) {
      if (command_trial_.write(*record))
        reporter_.countOut();
      else
        spdlog::error("the command record of the identification trial was not written");
    }
    code = estimate();
  } else if (node::stopRequested()) {
    code = 130;
  } else {
    spdlog::error("identification failed: {}", core_.failure());
  }
  if (options_.experiment_done) {
    ilc::TrialControl c;
    c.plant_id(service_.plant_id);
    c.trial(kIdentificationTrial);
    c.command(ilc::EXPERIMENT_DONE);
    c.samples(static_cast<std::uint32_t>(core_.samples()));
    publish(c);
  }
  // The record and the last command are re-sent until every reader has them.
  node::deliverBeforeExit(participant_);
  return code;
}

int IdentifierNode::estimate() {
  const ExperimentConfig& cfg = service_.config;
  const IdentificationData& record = core_.record();
  if (!options_.csv_out.empty()) {
    std::ofstream out(options_.csv_out);
    writeIdentificationCsv(out, record);
    if (!out) throw std::runtime_error("cannot write " + options_.csv_out);
  }
  const FlexibleJointParams start = initialGuess(cfg);
  const auto t0 = std::chrono::steady_clock::now();
  IdentificationResult r;
  try {
    r = identify(cfg, record);
  } catch (const std::exception& e) {
    spdlog::error("estimation failed: {}", e.what());
    return 1;
  }
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%s", formatReport(r, start, nullptr, elapsed).c_str());
  std::fflush(stdout);
  if (!options_.model_out.empty()) {
    char fit[64];
    std::snprintf(fit, sizeof fit, "%.2f", r.validation.fit_percent);
    writeFile(options_.model_out,
              modelYaml(r.estimate.model.params,
                        "Identified by flexarm-identifier from " + std::to_string(record.size()) +
                            " samples at T = " + fmt::format("{}", record.T) + " s (" +
                            cfg.identification.mode + ", focus " + cfg.identification.focus +
                            "); validation fit " + fit + " %."));
  }
  if (!options_.json_out.empty()) {
    nlohmann::json j = toJson(r, start, elapsed);
    j["experiment"] = {{"mode", cfg.identification.mode},
                       {"duration", cfg.identification.duration},
                       {"amplitude", cfg.identification.amplitude},
                       {"change_probability", cfg.identification.change_probability},
                       {"seed", cfg.identification.seed},
                       {"kp", cfg.identification.kp},
                       {"attempts", core_.attempts()}};
    writeFile(options_.json_out, j.dump(2) + "\n");
  }
  return r.estimate.converged ? 0 : 1;
}

int runIdentifier(const node::ServiceOptions& service, const IdentifierOptions& options) {
  IdentifierNode node(service, options);
  return node.run();
}

}  // namespace flexarm::identifier
