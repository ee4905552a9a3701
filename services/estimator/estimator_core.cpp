#include "estimator/estimator_core.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "protocol/record_checks.hpp"

namespace flexarm::estimator {
namespace {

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

void EstimatorCore::resetFor(std::int32_t trial, std::uint32_t attempt) noexcept {
  live_->reset();
  trial_ = trial;
  attempt_ = attempt;
  follower_.follow({trial, attempt});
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
  if (auto bad = protocol::checkSensorSample(sample, n_)) {
    reject(std::move(bad->field), std::move(bad->value), std::move(bad->why));
    return std::nullopt;
  }
  const std::uint32_t t = sample.index();
  const std::int32_t k = sample.trial();
  switch (follower_.observe(plant_id_, k, sample.attempt())) {
    case protocol::Follow::kCurrent:
      break;
    case protocol::Follow::kNewer:
      resetFor(k, sample.attempt());  // a newer attempt's sample before its RESET: begin it
      break;
    case protocol::Follow::kAhead:
      reject("trial", text(k),
             "more than one trial ahead of " + protocol::toString(*follower_.current()));
      return std::nullopt;
    case protocol::Follow::kStale:
    case protocol::Follow::kOtherPlant:
    case protocol::Follow::kInvalid:
      ignore();  // an earlier attempt's sample, late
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
  received_[t] = 1;
  ++received_count_;
  last_index_ = t;
  last_sample_ = sample;

  ilc::ArmAngleEstimate estimate;
  estimate.plant_id(plant_id_);
  estimate.trial(k);
  estimate.attempt(attempt_);
  estimate.index(t);
  estimate.theta_a_hat(
      live_->step(ArmSensorReading{sample.theta_m(), sample.arm_acc(), sample.theta_a_encoder()}));
  return estimate;
}

std::optional<ilc::EstimateTrial> EstimatorCore::onPlantTrial(const ilc::PlantTrial& record) {
  if (record.plant_id() != plant_id_ || record.trial() < 0) {
    ignore();  // another plant, or a trial outside the experiment (identification)
    return std::nullopt;
  }
  if (auto bad = protocol::checkPlantTrial(record, n_)) {
    reject(std::move(bad->field), std::move(bad->value), std::move(bad->why));
    return std::nullopt;
  }
  if (follower_.observe(plant_id_, record.trial(), record.attempt()) !=
      protocol::Follow::kCurrent) {
    // Another attempt's record than the one followed: an earlier one (late, or history
    // replayed after a restart), or one whose samples and controls never came here. Counted.
    ignore();
    return std::nullopt;
  }
  if (record.outcome() == ilc::TRIAL_ABORTED) {
    last_ = Disposition::kUsed;
    return std::nullopt;
  }
  if (answered_) {
    reject("trial", text(record.trial()),
           protocol::toString({record.trial(), record.attempt()}) +
               ": its EstimateTrial was published already");
    return std::nullopt;
  }

  ilc::EstimateTrial out;
  out.plant_id(plant_id_);
  out.trial(record.trial());
  out.attempt(record.attempt());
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
  if (auto bad = protocol::checkTrialControl(control, n_)) {
    reject(std::move(bad->field), std::move(bad->value), std::move(bad->why));
    return last_;
  }
  switch (control.command()) {
    case ilc::TRIAL_RESET:
    case ilc::TRIAL_START:
      switch (follower_.observe(plant_id_, k, control.attempt())) {
        case protocol::Follow::kNewer:
        case protocol::Follow::kAhead:  // the supervisor may move on by more than one trial
          resetFor(k, control.attempt());
          break;
        case protocol::Follow::kCurrent:
          break;  // the attempt followed now (begun by its RESET or by its first sample)
        case protocol::Follow::kStale:
        case protocol::Follow::kOtherPlant:
        case protocol::Follow::kInvalid:
          ignore();  // an earlier attempt's control: history replayed, or late
          return last_;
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
