#include "node/command_log.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace flexarm::node {

CommandLog::CommandLog(std::uint32_t plant_id, std::uint32_t samples)
    : plant_id_(plant_id), n_(samples) {
  if (samples == 0 || samples >= ilc::kMaxTrialSamples) {
    throw std::invalid_argument("CommandLog: samples = " + std::to_string(samples) +
                                " must be 1 .. " + std::to_string(ilc::kMaxTrialSamples - 1));
  }
  stamp_.assign(n_, 0);
  u_fb_.assign(n_, 0.0);
  u_ilc_.assign(n_, 0.0);
  u_.assign(n_, 0.0);
}

void CommandLog::clear() noexcept {
  if (logged_ > 0) {
    std::fill(stamp_.begin(), stamp_.end(), std::uint64_t{0});
    std::fill(u_fb_.begin(), u_fb_.end(), 0.0);
    std::fill(u_ilc_.begin(), u_ilc_.end(), 0.0);
    std::fill(u_.begin(), u_.end(), 0.0);
  }
  logged_ = 0;
  attempt_ = 0;
  trial_.reset();
}

void CommandLog::add(const ilc::ActuatorCommand& c) noexcept {
  if (c.plant_id() != plant_id_ || c.sensor_stamp_ns() == 0 || c.index() >= n_) return;
  if (trial_ != c.trial() || attempt_ != c.attempt()) {
    clear();
    trial_ = c.trial();
    attempt_ = c.attempt();
  }
  const std::uint32_t t = c.index();
  if (stamp_[t] == 0) ++logged_;
  stamp_[t] = c.sensor_stamp_ns();
  u_fb_[t] = c.u_fb();
  u_ilc_[t] = c.u_ilc();
  u_[t] = c.u();
}

std::optional<ilc::CommandTrial> CommandLog::take(std::int32_t trial, std::uint32_t attempt) {
  if (trial_ != trial || attempt_ != attempt || logged_ == 0) return std::nullopt;
  ilc::CommandTrial record;
  record.plant_id(plant_id_);
  record.trial(trial);
  record.attempt(attempt);
  record.sensor_stamp_ns(stamp_);
  record.u_fb(u_fb_);
  record.u_ilc(u_ilc_);
  record.u(u_);
  clear();
  return record;
}

}  // namespace flexarm::node
