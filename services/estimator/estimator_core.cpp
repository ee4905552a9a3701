#include "estimator/estimator_core.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

namespace flexarm::estimator {
namespace {

std::string text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.12g", v);
  return buf;
}

template <class Int>
std::string text(Int v) {
  return std::to_string(v);
}

}  // namespace

EstimatorCore::EstimatorCore(const ExperimentConfig& cfg, std::uint32_t plant_id)
    : plant_id_(plant_id),
      n_(static_cast<std::uint32_t>(cfg.trialSamples())),
      live_(makeArmAngleEstimator(cfg.estimator.kind, estimatorParams(cfg))),
      batch_(makeArmAngleEstimator(cfg.estimator.kind, estimatorParams(cfg))),
      kind_(live_->name()),
      received_(n_ + 1, 0) {}

void EstimatorCore::ignore() noexcept {
  last_ = Disposition::kIgnored;
  ++ignored_;
}

void EstimatorCore::reject(std::string field, std::string value, std::string why) {
  last_ = Disposition::kRejected;
  rejection_.field = std::move(field);
  rejection_.value = std::move(value);
  rejection_.why = std::move(why);
}

void EstimatorCore::resetFor(std::int32_t trial) noexcept {
  live_->reset();
  trial_ = trial;
  std::fill(received_.begin(), received_.end(), 0);
  received_count_ = 0;
  last_index_ = -1;
  answered_ = false;
}

std::optional<ilc::ArmAngleEstimate> EstimatorCore::onSensor(const ilc::SensorSample& sample) {
  if (sample.plant_id() != plant_id_ || sample.trial() < 0) {
    ignore();  // another plant, or a trial outside the experiment (identification)
    return std::nullopt;
  }
  const std::pair<const char*, double> channels[] = {{"theta_m", sample.theta_m()},
                                                     {"arm_acc", sample.arm_acc()},
                                                     {"theta_a_encoder", sample.theta_a_encoder()}};
  for (const auto& [name, value] : channels) {
    if (!std::isfinite(value)) {
      reject(name, text(value), "not finite");
      return std::nullopt;
    }
  }
  const std::uint32_t t = sample.index();
  if (t > n_) {
    reject("index", text(t), "beyond the trial's last sample N = " + text(n_));
    return std::nullopt;
  }
  const std::int32_t k = sample.trial();
  if (k >= 0 && k == trial_ + 1) {
    resetFor(k);  // the first sample of the next trial resets as RESET k would
  } else if (k == trial_ && t == 0 && last_index_ >= 0 && sample.stamp_ns() > last_stamp_) {
    resetFor(k);  // sample 0 taken after every sample seen: a new attempt at this trial
  } else if (k != trial_) {
    reject("trial", text(k), "neither the current trial " + text(trial_) + " nor the next one");
    return std::nullopt;
  }
  if (static_cast<std::int64_t>(t) == last_index_ && last_sample_ && sample == *last_sample_) {
    ignore();  // the same sample again (a lockstep plant that got no command for it)
    return std::nullopt;
  }
  if (static_cast<std::int64_t>(t) <= last_index_) {
    reject("index", text(t),
           std::string(received_[t] ? "duplicate" : "out of order") + ": index " +
               text(last_index_) + " was received already");
    return std::nullopt;
  }
  last_ = Disposition::kUsed;
  last_stamp_ = std::max(last_stamp_, sample.stamp_ns());
  received_[t] = 1;
  ++received_count_;
  last_index_ = t;
  last_sample_ = sample;

  ilc::ArmAngleEstimate estimate;
  estimate.plant_id(plant_id_);
  estimate.trial(k);
  estimate.index(t);
  estimate.theta_a_hat(
      live_->step(ArmSensorReading{sample.theta_m(), sample.arm_acc(), sample.theta_a_encoder()}));
  return estimate;
}

bool EstimatorCore::checkRecord(const std::vector<double>& v, const char* name) {
  // u holds the N applied inputs; every other series the N + 1 samples.
  const bool input = std::string(name) == "u";
  const std::size_t expected = input ? n_ : n_ + 1;
  if (v.size() != expected) {
    reject(std::string(name) + ".size()", text(v.size()),
           std::string(input ? "expected N = " : "expected N + 1 = ") + text(expected));
    return false;
  }
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) {
      reject(std::string(name) + "[" + text(i) + "]", text(v[i]), "not finite");
      return false;
    }
  }
  return true;
}

std::optional<ilc::EstimateTrial> EstimatorCore::onPlantTrial(const ilc::PlantTrial& record) {
  if (record.plant_id() != plant_id_ || record.trial() < 0) {
    ignore();  // another plant, or a trial outside the experiment (identification)
    return std::nullopt;
  }
  if (record.trial() != trial_) {
    reject("trial", text(record.trial()), "not the current trial " + text(trial_));
    return std::nullopt;
  }
  if (record.outcome() == ilc::TRIAL_ABORTED) {
    last_ = Disposition::kUsed;
    return std::nullopt;
  }
  if (record.outcome() != ilc::TRIAL_COMPLETED) {
    reject("outcome", text(static_cast<std::uint32_t>(record.outcome())), "unknown outcome");
    return std::nullopt;
  }
  if (answered_) {
    reject("trial", text(record.trial()), "its EstimateTrial was published already");
    return std::nullopt;
  }
  if (!checkRecord(record.theta_m(), "theta_m") || !checkRecord(record.arm_acc(), "arm_acc") ||
      !checkRecord(record.theta_a_encoder(), "theta_a_encoder") ||
      !checkRecord(record.u(), "u")) {
    return std::nullopt;
  }

  ilc::EstimateTrial out;
  out.plant_id(plant_id_);
  out.trial(record.trial());
  out.estimator(kind_);
  std::vector<double>& hat = out.theta_a_hat();
  hat.resize(n_ + 1);
  batch_->reset();
  for (std::uint32_t t = 0; t <= n_; ++t) {
    hat[t] = batch_->step(
        ArmSensorReading{record.theta_m()[t], record.arm_acc()[t], record.theta_a_encoder()[t]});
  }
  std::vector<std::uint32_t>& missing = out.missing();
  missing.reserve(n_ + 1 - received_count_);
  for (std::uint32_t t = 0; t <= n_; ++t) {
    if (!received_[t]) missing.push_back(t);
  }
  answered_ = true;
  last_ = Disposition::kUsed;
  return out;
}

Disposition EstimatorCore::onControl(const ilc::TrialControl& control) {
  if (control.plant_id() != plant_id_) {
    ignore();
    return last_;
  }
  const std::int32_t k = control.trial();
  if (k < 0) {
    ignore();  // a trial outside the experiment (identification): not the estimator's
    return last_;
  }
  switch (control.command()) {
    case ilc::TRIAL_RESET:
    case ilc::TRIAL_START:
      if (control.samples() != n_) {
        reject("samples", text(control.samples()), "expected N = " + text(n_));
        return last_;
      }
      if (k < trial_) {
        reject("trial", text(k), "stale: trial " + text(trial_) + " is current");
        return last_;
      }
      // A late RESET of the trial whose samples are coming in (it preceded this run; control
      // and samples are different topics) is not acted on; a repeat starts with a new sample 0.
      if (control.command() == ilc::TRIAL_RESET && k == trial_ && last_index_ >= 0 &&
          last_index_ < static_cast<std::int64_t>(n_) && !answered_) {
        ignore();
        return last_;
      }
      // START of a trial the core is not set up for (its RESET went missing, or a repeat).
      if (control.command() == ilc::TRIAL_RESET || k != trial_ || answered_ ||
          last_index_ == static_cast<std::int64_t>(n_)) {
        resetFor(k);
      }
      break;
    case ilc::TRIAL_STOP:
    case ilc::TRIAL_ABORT:
      break;
    case ilc::EXPERIMENT_DONE:
      done_ = true;
      break;
    default:
      reject("command", text(static_cast<std::uint32_t>(control.command())), "unknown command");
      return last_;
  }
  last_ = Disposition::kUsed;
  return last_;
}

}  // namespace flexarm::estimator
