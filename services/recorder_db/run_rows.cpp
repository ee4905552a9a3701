#include "recorder_db/run_rows.hpp"

#include <cmath>
#include <tuple>

namespace flexarm::recorder_db {
namespace {

// NaN equals NaN; everything else exactly.
bool same(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

}  // namespace

bool SensorRow::operator==(const SensorRow& o) const {
  return std::tie(plant_id, trial, attempt, idx, stamp_ns) ==
             std::tie(o.plant_id, o.trial, o.attempt, o.idx, o.stamp_ns) &&
         same(theta_m, o.theta_m) && same(arm_acc, o.arm_acc) &&
         same(theta_a_encoder, o.theta_a_encoder);
}

bool CommandRow::operator==(const CommandRow& o) const {
  return std::tie(plant_id, trial, attempt, idx, sensor_stamp_ns) ==
             std::tie(o.plant_id, o.trial, o.attempt, o.idx, o.sensor_stamp_ns) &&
         same(u_fb, o.u_fb) && same(u_ilc, o.u_ilc) && same(u, o.u);
}

bool EstimateRow::operator==(const EstimateRow& o) const {
  return std::tie(plant_id, trial, attempt, idx) == std::tie(o.plant_id, o.trial, o.attempt, o.idx) &&
         same(theta_a_hat, o.theta_a_hat);
}

bool IlcInputRow::operator==(const IlcInputRow& o) const {
  return std::tie(plant_id, iteration, idx) == std::tie(o.plant_id, o.iteration, o.idx) &&
         same(u, o.u);
}

bool PlantTrialRow::operator==(const PlantTrialRow& o) const {
  return std::tie(plant_id, trial, attempt, outcome, start_ns, end_ns, missed_commands, reason,
                  samples) == std::tie(o.plant_id, o.trial, o.attempt, o.outcome, o.start_ns,
                                       o.end_ns, o.missed_commands, o.reason, o.samples);
}

bool EstimateTrialRow::operator==(const EstimateTrialRow& o) const {
  return std::tie(plant_id, trial, attempt, estimator, samples, missing, missing_indices) ==
         std::tie(o.plant_id, o.trial, o.attempt, o.estimator, o.samples, o.missing,
                  o.missing_indices);
}

bool CommandTrialRow::operator==(const CommandTrialRow& o) const {
  return std::tie(plant_id, trial, attempt, samples, answered) ==
         std::tie(o.plant_id, o.trial, o.attempt, o.samples, o.answered);
}

bool AttemptRow::operator==(const AttemptRow& o) const {
  return std::tie(plant_id, trial, attempt, status, reason) ==
         std::tie(o.plant_id, o.trial, o.attempt, o.status, o.reason);
}

bool TrialRow::operator==(const TrialRow& o) const {
  return std::tie(plant_id, iteration, attempt, start_ns, end_ns, samples) ==
             std::tie(o.plant_id, o.iteration, o.attempt, o.start_ns, o.end_ns, o.samples) &&
         same(max_error_encoder, o.max_error_encoder) &&
         same(max_error_estimate, o.max_error_estimate) &&
         same(rms_error_encoder, o.rms_error_encoder) &&
         same(rms_error_estimate, o.rms_error_estimate) && same(ratio, o.ratio);
}

bool StatusRow::operator==(const StatusRow& o) const {
  return std::tie(stamp_ns, role, plant_id, ready_trial, messages_in, messages_rejected,
                  messages_out, last_error) ==
         std::tie(o.stamp_ns, o.role, o.plant_id, o.ready_trial, o.messages_in,
                  o.messages_rejected, o.messages_out, o.last_error);
}

bool AppliedInputRow::operator==(const AppliedInputRow& o) const {
  return std::tie(plant_id, trial, attempt, idx) == std::tie(o.plant_id, o.trial, o.attempt, o.idx) &&
         same(u, o.u);
}

bool TrialEstimateRow::operator==(const TrialEstimateRow& o) const {
  return std::tie(plant_id, trial, attempt, idx) == std::tie(o.plant_id, o.trial, o.attempt, o.idx) &&
         same(theta_a_hat, o.theta_a_hat);
}

bool ControlRow::operator==(const ControlRow& o) const {
  return std::tie(stamp_ns, plant_id, trial, attempt, command, samples, purpose, iteration) ==
         std::tie(o.stamp_ns, o.plant_id, o.trial, o.attempt, o.command, o.samples, o.purpose,
                  o.iteration);
}

bool TrialStateRow::operator==(const TrialStateRow& o) const {
  return std::tie(stamp_ns, plant_id, trial, attempt, phase, idx) ==
         std::tie(o.stamp_ns, o.plant_id, o.trial, o.attempt, o.phase, o.idx);
}

}  // namespace flexarm::recorder_db
