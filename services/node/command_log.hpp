#pragma once
// CommandLog: the commands one service sent in a trial, kept to publish them as one
// CommandTrial record when the trial is over (the record that lets the recorder fill the gaps
// of the live command stream).
//
// A command of another (trial, attempt) than the one logged starts a new log.
// Holds N slots (t = 0 .. N-1), preallocated at construction: add() never allocates, so it
// can run on the latency path right after a command is written. Commands with
// sensor_stamp_ns 0 answer no sample (a stale-timeout 0 V) and are not logged; a second
// command for an index replaces the first. A slot without a command has sensor_stamp_ns 0
// and values 0.
#include <cstdint>
#include <optional>
#include <vector>

#include "flexarm_idl/flexarm.h"

namespace flexarm::node {

class CommandLog {
 public:
  // N = `samples` slots, 1 .. ilc::kMaxTrialSamples - 1. Throws std::invalid_argument
  // naming the value otherwise.
  CommandLog(std::uint32_t plant_id, std::uint32_t samples);

  // Logs `c` if it is for this plant, answers a sample and has an index < N (otherwise
  // ignored). Never throws, never allocates.
  void add(const ilc::ActuatorCommand& c) noexcept;

  // The record of `trial`'s `attempt`: CommandTrial{plant, trial, attempt, the N slots}, and
  // the log is cleared. nullopt when the log holds no command of that attempt. Throws
  // std::bad_alloc at most.
  std::optional<ilc::CommandTrial> take(std::int32_t trial, std::uint32_t attempt);

  // Commands logged for the trial logged now.
  std::uint32_t logged() const noexcept { return logged_; }
  std::uint32_t samples() const noexcept { return n_; }

 private:
  void clear() noexcept;

  std::uint32_t plant_id_;
  std::uint32_t n_;
  std::optional<std::int32_t> trial_;  // the trial the slots hold; none when empty
  std::uint32_t attempt_ = 0;          // and its attempt
  std::uint32_t logged_ = 0;
  std::vector<std::uint64_t> stamp_;
  std::vector<double> u_fb_, u_ilc_, u_;
};

}  // namespace flexarm::node
