#include "learner/learner_node.hpp"

#include "learner/learner_state_store.hpp"

#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "dds/topics.hpp"
#include "flexarm_idl/names.hpp"

namespace flexarm::learner {
namespace {

double millis(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double, std::milli>(d).count();
}

}  // namespace

LearnerNode::LearnerNode(const node::ServiceOptions& options, const PlantSelection& plants)
    : all_plants_(plants.all),
      state_dir_(plants.state_dir),
      core_(options.config),
      notifier_(std::make_shared<dds::Notifier>()),
      participant_(options.ddsOptions()),
      input_writer_(participant_, dds::topic::kIlcInput, dds::profile::kTrialRecordWriter),
      plant_reader_(participant_, dds::topic::kPlantTrial, dds::profile::kTrialReader,
                    dds::ReaderMode::Queue, notifier_),
      estimate_reader_(participant_, dds::topic::kEstimateTrial, dds::profile::kTrialReader,
                       dds::ReaderMode::Queue, notifier_),
      control_reader_(participant_, dds::topic::kTrialControl, dds::profile::kControlReader,
                      dds::ReaderMode::Queue, notifier_) {
  if (plants.ids.empty() && plants.configs.empty() && !plants.all)
    throw std::invalid_argument("learner: no plant to serve (give --plant-ids or --all-plants)");
  if (all_plants_) {
    status_reader_.emplace(participant_, dds::topic::kStatus, dds::profile::kStatusReader,
                           dds::ReaderMode::Queue, notifier_);
  }
  spdlog::info(
      "learner: N = {}, T = {} s, law {}, solver {} ({} kB), lambda = {}, rho = {}, feed-forward "
      "limit {} V, "
      "plants {}{}",
      core_.samples(), core_.sampleTime(), ilcLawName(options.config.ilc.law),
      ilcSolverName(options.config.ilc.solver), core_.law().memoryBytes() / 1024,
      options.config.ilc.lambda, options.config.ilc.rho, core_.inputLimit(),
      plants.ids.empty() ? std::string("-") : formatIndices(plants.ids, 64),
      plants.all ? " and every plant seen" : "");
  for (const auto& [plant, path] : plants.configs) {
    // A plant with a config of its own (a rig designed on its own identified model).
    ExperimentConfig cfg;
    try {
      cfg = loadExperimentConfig(path);
    } catch (const ConfigError& e) {
      throw std::invalid_argument("learner: --plant-config " + std::to_string(plant) + "=" + path +
                                  ": " + e.what());
    }
    core_.addDesign(plant, cfg);
    spdlog::info("plant {}: ILC designed on its own config {} ({} kB)", plant, path,
                 core_.law(plant).memoryBytes() / 1024);
  }
  std::vector<std::uint32_t> ids = plants.ids;
  for (const auto& entry : plants.configs) ids.push_back(entry.first);
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  for (std::uint32_t p : ids) serve(p);
}

LearnerNode::Served& LearnerNode::serve(std::uint32_t plant) {
  Served& s = served_[plant];
  s.reporter = std::make_unique<node::StatusReporter>(participant_, ilc::ROLE_LEARNER, plant);
  std::optional<LearnerState> stored;
  if (!state_dir_.empty())
    stored = loadLearnerState(state_dir_, plant, core_.samples(), core_.sampleTime());
  if (stored) {
    s.pending = core_.resume(plant, stored->iteration, stored->U,
                             stored->adjoint ? ilc::TRIAL_ADJOINT : ilc::TRIAL_LEARNING,
                             stored->learning_iteration, stored->E);
    s.handled_trial = stored->iteration - 1;  // the input of trial k came from trial k - 1
    spdlog::info("plant {}: resumed at trial {} ({} trial of iteration {}) from {}", plant,
                 stored->iteration, stored->adjoint ? "adjoint" : "learning",
                 stored->learning_iteration, learnerStatePath(state_dir_, plant));
  } else {
    s.pending = core_.initialInput(plant);
    save(plant);
  }
  s.pending_received.reset();
  publishPending(plant, s);
  s.reporter->publish();
  return s;
}

void LearnerNode::save(std::uint32_t plant) {
  if (state_dir_.empty()) return;
  LearnerState st;
  st.plant_id = plant;
  st.iteration = core_.iteration(plant);
  st.sample_time = core_.sampleTime();
  st.U = core_.input(plant);
  st.adjoint = core_.purpose(plant) == ilc::TRIAL_ADJOINT;
  st.learning_iteration = core_.learningIteration(plant);
  st.E = core_.pendingError(plant);
  try {
    saveLearnerState(state_dir_, st);
  } catch (const std::exception& e) {
    // Learning goes on; only a restart from this state is lost.
    spdlog::error("plant {}: state not saved: {}", plant, e.what());
  }
}

LearnerNode::Served* LearnerNode::servedFor(std::uint32_t plant, bool may_add) {
  const auto it = served_.find(plant);
  if (it != served_.end()) return &it->second;
  if (!all_plants_ || !may_add) return nullptr;
  spdlog::info("plant {} seen: now serving it", plant);
  return &serve(plant);
}

bool LearnerNode::allDone() {
  if (served_.empty()) return false;
  bool all = true;
  for (auto& [plant, s] : served_) {
    if (!s.done_trial) {
      all = false;
    } else if (s.handled_trial < *s.done_trial && !s.gave_up) {
      if (Clock::now() - *s.done_at < kDoneLimit) {
        all = false;
      } else {
        spdlog::warn(
            "plant {}: no usable records of trial {} within {} ms of EXPERIMENT_DONE: "
            "no input for trial {}",
            plant, *s.done_trial, kDoneLimit.count(), *s.done_trial + 1);
        s.gave_up = true;
      }
    }
  }
  return all;
}

void LearnerNode::publishPending(std::uint32_t plant, Served& s) {
  if (!s.pending) return;
  if (!input_writer_.write(*s.pending)) {
    spdlog::error("ilc_input: the writer refused iteration {} for plant {}; retrying",
                  s.pending->iteration(), plant);
    return;
  }
  s.reporter->countOut();
  const std::int32_t iteration = s.pending->iteration();
  if (s.pending_received) {
    const double since_record = millis(Clock::now() - *s.pending_received);
    const std::uint64_t now_ns = node::monotonicNs();
    const std::string since_end =
        s.pending_trial_end_ns > 0 && now_ns >= s.pending_trial_end_ns
            ? fmt::format(", {:.3f} ms after the trial's end",
                          1e-6 * static_cast<double>(now_ns - s.pending_trial_end_ns))
            : std::string();
    ++s.updates;
    s.latency_sum_ms += since_record;
    s.latency_max_ms = std::max(s.latency_max_ms, since_record);
    spdlog::info("published U({}) for plant {}: {:.3f} ms after receipt of the second record{}",
                 iteration, plant, since_record, since_end);
  } else {
    spdlog::info("published U({}) (zeros) for plant {}", iteration, plant);
  }
  s.pending.reset();
  s.pending_received.reset();
  s.pending_trial_end_ns = 0;
  s.reporter->setReadyTrial(iteration);
}

void LearnerNode::handle(std::uint32_t plant, const Outcome& out, const char* topic,
                         std::int32_t trial, Clock::time_point received) {
  Served* s = servedFor(plant, false);
  if (s == nullptr) {
    ++other_plant_;
    return;
  }
  node::StatusReporter& reporter = *s->reporter;
  switch (out.disposition) {
    case Disposition::kHeld:
      // The missing indices are logged with the update or the refusal that follows.
      spdlog::debug("{} plant {} trial {}: held, waiting for the other record", topic, plant,
                    trial);
      return;
    case Disposition::kUpdated: {
      ++updates_;
      s->handled_trial = std::max(s->handled_trial, trial);
      const ilc::IlcInput& in = *out.input;
      double peak = 0.0;
      for (double v : in.u()) peak = std::max(peak, std::abs(v));
      spdlog::info(
          "plant {} trial {}: {} computed in {:.3f} ms, max |u| = {:.4f} V{}", plant, trial,
          in.purpose() == ilc::TRIAL_ADJOINT
              ? fmt::format("the input of adjoint trial {} (iteration {})", in.iteration(),
                            in.learning_iteration())
              : fmt::format("U({})", in.iteration()),
          millis(out.update_time), peak,
          out.missing.empty() ? std::string()
                              : fmt::format(" (the estimator missed {} live samples: {})",
                                            out.missing.size(), formatIndices(out.missing)));
      if (s->pending) {
        spdlog::error("ilc_input: iteration {} for plant {} was never published; replaced by {}",
                      s->pending->iteration(), plant, in.iteration());
      }
      s->pending = in;
      save(plant);
      s->pending_received = received;
      s->pending_trial_end_ns = out.trial_end_ns;
      publishPending(plant, *s);
      return;
    }
    case Disposition::kOtherPlant:
      ++other_plant_;
      return;
    case Disposition::kIgnored:
      ++ignored_;
      reporter.reject(topic, out.field, out.value, out.why);
      return;
    case Disposition::kStale:
      ++stale_;
      spdlog::debug("{} plant {} trial {}: stale ({})", topic, plant, trial, out.reason());
      return;
    case Disposition::kNotLearning:
      spdlog::debug("{} plant {} trial {}: not a learning trial, ignored", topic, plant, trial);
      return;
    case Disposition::kRejected:
      ++rejected_;
      reporter.reject(topic, out.field, out.value, out.why);
      return;
    case Disposition::kRefused:
      ++refusals_;
      s->handled_trial = std::max(s->handled_trial, trial);
      reporter.reject(topic, out.field, out.value, out.why);
      spdlog::error("{} plant {} trial {}: refused ({}); no input for trial {} published{}", topic,
                    plant, trial, out.reason(), trial + 1,
                    out.missing.empty()
                        ? std::string()
                        : fmt::format("; the estimator missed {} live samples: {}",
                                      out.missing.size(), formatIndices(out.missing)));
      return;
  }
}

int LearnerNode::run() {
  bool done = false;
  while (!done && !node::stopRequested()) {
    const std::uint64_t seen = notifier_->generation();
    if (status_reader_) {
      for (const ilc::ServiceStatus& st : status_reader_->drain()) {
        if (st.role() != ilc::ROLE_LEARNER) servedFor(st.plant_id(), true);
      }
    }
    // Records first, so that everything that came before EXPERIMENT_DONE is handled.
    for (const ilc::PlantTrial& t : plant_reader_.drain()) {
      const Clock::time_point received = Clock::now();
      Served* s = servedFor(t.plant_id(), true);
      if (s != nullptr) s->reporter->countIn();
      handle(t.plant_id(), core_.onPlantTrial(t, received), "plant_trial", t.trial(), received);
    }
    for (const ilc::EstimateTrial& e : estimate_reader_.drain()) {
      const Clock::time_point received = Clock::now();
      Served* s = servedFor(e.plant_id(), true);
      if (s != nullptr) s->reporter->countIn();
      handle(e.plant_id(), core_.onEstimateTrial(e, received), "estimate_trial", e.trial(),
             received);
    }
    for (const ilc::TrialControl& c : control_reader_.drain()) {
      Served* s = servedFor(c.plant_id(), c.command() != ilc::EXPERIMENT_DONE);
      if (s == nullptr) {
        ++other_plant_;
        continue;
      }
      s->reporter->countIn();
      if (std::string(ilc::name(c.command())) == "unknown") {
        ++rejected_;
        s->reporter->reject("trial_control", "command",
                            std::to_string(static_cast<std::uint32_t>(c.command())),
                            "unknown command");
        continue;
      }
      if (c.trial() < 0) {
        ++rejected_;
        s->reporter->reject("trial_control", "trial", std::to_string(c.trial()), "must be >= 0");
        continue;
      }
      if (c.command() == ilc::EXPERIMENT_DONE && !s->done_trial) {
        spdlog::info("plant {}: EXPERIMENT_DONE after trial {}", c.plant_id(), c.trial());
        s->done_trial = c.trial();
        s->done_at = Clock::now();
      }
    }
    for (auto& [plant, s] : served_) {
      publishPending(plant, s);
      s.reporter->tick();
    }
    done = allDone();
    if (!done) notifier_->wait_for_change(seen, std::chrono::milliseconds(50));
  }
  // The last input U(K+1) was just written (ASYNCHRONOUS): let it reach the recorder.
  node::deliverBeforeExit(participant_);
  for (auto& [plant, s] : served_) {
    s.reporter->publish();
    spdlog::info(
        "plant {}: stops at iteration {}, {} inputs published, second record to "
        "publication mean {:.3f} ms, max {:.3f} ms",
        plant, core_.iteration(plant), s.updates,
        s.updates > 0 ? s.latency_sum_ms / static_cast<double>(s.updates) : 0.0, s.latency_max_ms);
  }
  spdlog::info(
      "learner stops serving {} plants: {} updates, {} refused, {} malformed, {} "
      "ignored, {} stale (earlier trials and attempts), {} for other plants",
      served_.size(), updates_, refusals_, rejected_, ignored_, stale_, other_plant_);
  return 0;
}

}  // namespace flexarm::learner
