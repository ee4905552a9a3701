#pragma once
// The learner's persisted state, one file per plant: the iteration k whose records it waits
// for and U_k, written after every update so that a restarted learner resumes exactly where
// it stopped (the trial records of trial k come again through their TRANSIENT_LOCAL
// durability, and U_{k+1} is then bit for bit what the undisturbed learner would compute).
//
// DIR/plant_<id>.state, text, values as C99 hexadecimal floats (exact round trip):
//   flexarm-learner-state 1
//   plant_id <id>
//   iteration <k>
//   sample_time <T>
//   samples <N>
//   <u_k(0)>
//   ...                      (N lines)
// A learner whose law runs adjoint trials (model_free) writes version 2 when its trial number
// is not its learning iteration: after `samples`, the lines
//   purpose <learning|adjoint>   (of the trial k it waits for)
//   learning_iteration <i>
// then U_i (N lines) and, for an adjoint trial, E of learning trial i (N more lines).
// Written to a temporary file in DIR, flushed to disk, then renamed over the old one: a crash
// at any point leaves the previous state or the new one, never a mix.
#include <cstdint>
#include <optional>
#include <string>

#include <Eigen/Dense>

namespace flexarm::learner {

struct LearnerState {
  std::uint32_t plant_id = 0;
  std::int32_t iteration = 0;  ///< the trial k whose records the learner waits for
  double sample_time = 0.0;
  Eigen::VectorXd U;                     ///< N values: U_i
  bool adjoint = false;                  ///< trial k is an adjoint trial
  std::int32_t learning_iteration = -1;  ///< i; < 0: = iteration (version 1)
  Eigen::VectorXd E;                     ///< adjoint: N values, E of learning trial i; else empty
};

/// DIR/plant_<id>.state.
std::string learnerStatePath(const std::string& dir, std::uint32_t plant_id);

/// Writes `state` atomically (creates DIR when missing). Throws std::runtime_error naming the
/// file and the system's message when it cannot be written.
void saveLearnerState(const std::string& dir, const LearnerState& state);

/// Reads the state of `plant_id`; std::nullopt when DIR has none. Throws std::runtime_error
/// naming the file, the line, the field and the value for a malformed file: a wrong header,
/// another plant id, iteration < 0, learning_iteration outside 0 .. iteration, a purpose other
/// than learning or adjoint, a sample time or sample count other than `sample_time` and
/// `samples` (the file belongs to another configuration), a value that is not a finite number,
/// or too few or too many values.
std::optional<LearnerState> loadLearnerState(const std::string& dir, std::uint32_t plant_id,
                                             int samples, double sample_time);

}  // namespace flexarm::learner
