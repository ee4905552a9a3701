#pragma once
// LearnerCore: the ILC update of protocol step 7, per plant, without DDS.
//
// Per served plant it holds the current iteration k, the input U_k (N values u_k(0..N-1)) and
// the records of one attempt at trial k received so far: a record of a newer attempt (a
// repeat) replaces those of an older one, a record of an older attempt, or of an attempt
// already learnt from or refused, is stale (counted, not an error), as is any record of a
// trial < k (history replayed after a restart). When it holds both PlantTrial and
// EstimateTrial of the same (k, attempt), in either order, it computes
//   E_k     = [r(1) .. r(N)] - theta_a_hat[1 .. N]
//   U_{k+1} = the learning law of ilc.law on TrialData{U_k, E_k, PlantTrial.u}
//             (norm_optimal: Q (U_k + L E_k) by RiccatiIlc, O(N) per update, or LiftedIlc)
// and returns IlcInput{plant, k+1, T, U_{k+1}} to publish.
// Trials and learning iterations: a law without adjoint trials learns from every trial, and
// trial k is iteration k. A law with adjoint trials (model_free) asks for one after each
// learning trial: from learning trial k of iteration i it returns IlcInput{k+1, TRIAL_ADJOINT,
// i, law.adjointInput(U_i, E_k)}, holds E_k, and from the records of adjoint trial k+1 it
// computes U_{i+1} = law.next(U_i, E_k, adjoint_E = E_{k+1}) for learning trial k+2. A malformed
// record (what protocol::checkPlantTrial / checkEstimateTrial refuse) is rejected: dropped, and
// whatever the learner holds stays (a stranger's bad message cannot discard a good record).
// A well-formed record that cannot be used (an aborted trial), or an update whose input
// would exceed controller.u_max, is refused: nothing is published, both held records of
// trial k are dropped, the iteration stays k (the supervisor repeats trial k and the
// controller keeps U_k).
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "config/experiment_config.hpp"
#include "flexarm_idl/flexarm.h"
#include "ilc/learning_law.hpp"
#include "protocol/plant_ids.hpp"

namespace flexarm::learner {

// What became of one received record.
enum class Disposition {
  kHeld,         // valid for the current iteration; waiting for the other record of the trial
  kUpdated,      // both records were there and valid: `input` holds U_{k+1}
  kOtherPlant,   // for a plant this learner does not serve (not an error: plants share domains)
  kIgnored,      // a trial beyond the current iteration (future)
  kStale,        // an earlier trial, or an earlier attempt at the current one than the one held
                 // or learnt from (late, duplicate, history replayed after a restart):
                 // counted, not an error
  kNotLearning,  // trial < 0: the identification trial (kIdentificationTrial), not an error
  kRefused,      // aborted trial or an input beyond the limits; the trial must be repeated
  kRejected,     // malformed record: dropped, the held records of the trial stay
};

const char* toString(Disposition d) noexcept;

using protocol::formatIndices;
using protocol::parsePlantConfig;
using protocol::parsePlantIds;

struct Outcome {
  Disposition disposition = Disposition::kHeld;
  std::optional<ilc::IlcInput> input;  // set only for kUpdated: publish it
  // kIgnored / kRefused / kRejected: what failed, in StatusReporter::reject's terms.
  std::string field;  // e.g. "trial", "outcome", "theta_a_hat.size", "theta_a_hat[17]"
  std::string value;  // the offending value, printed
  std::string why;    // e.g. "not finite", "expected N + 1 = 376"
  // Indices the estimator never received live (EstimateTrial.missing of the pair used or
  // refused); for the log only: the estimate itself is recomputed over the whole record.
  std::vector<std::uint32_t> missing;
  // kUpdated: steady_clock time from the arrival of the second record of the pair to U_{k+1}
  // being ready (checks, error, update, range check, message built).
  std::chrono::nanoseconds update_time{0};
  // kUpdated: PlantTrial.end_ns of the trial learnt from (the plant's CLOCK_MONOTONIC).
  std::uint64_t trial_end_ns = 0;

  // "field = value: why", or "" when there is nothing to report.
  std::string reason() const;
};

class LearnerCore {
 public:
  // Designs the ILC on the nominal closed loop (designExperiment(cfg).ilc, ref_out = r(1..N)).
  // Throws what designExperiment throws (std::invalid_argument, std::runtime_error).
  explicit LearnerCore(const ExperimentConfig& cfg);

  // `plant` gets a design of its own, on `cfg` (a lab of many rigs: each rig's ILC on its own
  // identified model, its own reference output and u_max); the other plants keep the one of
  // the constructor. Call before the plant's first record. Throws what designExperiment
  // throws, and std::invalid_argument naming the plant and both values when cfg's N or T
  // differs from the learner's (every plant's input has N values of period T).
  void addDesign(std::uint32_t plant, const ExperimentConfig& cfg);
  bool hasOwnDesign(std::uint32_t plant) const noexcept;

  // Starts serving `plant` at iteration 0 with U_0 = 0, dropping any state it had, and returns
  // IlcInput{plant, 0, T, N zeros} to publish. Never throws except std::bad_alloc.
  ilc::IlcInput initialInput(std::uint32_t plant);

  // Starts serving `plant` at trial `iteration` with U_i = `U` (a restart from the persisted
  // state), dropping any state it had, and returns the input of that trial to publish again:
  // IlcInput{plant, k, T, U} for a learning trial; for an adjoint trial (`purpose`
  // TRIAL_ADJOINT, E = E of the learning trial before it) law.adjointInput(U, E), bit for bit
  // the one published before. Throws std::invalid_argument naming the value when iteration <
  // 0, learning_iteration outside 0 .. iteration, U (or E for an adjoint trial) has not N
  // values, a value is not finite, U exceeds controller.u_max (ilc_max), or an adjoint trial
  // with a law that has none.
  ilc::IlcInput resume(std::uint32_t plant, std::int32_t iteration, const Eigen::VectorXd& U,
                       ilc::TrialPurpose purpose = ilc::TRIAL_LEARNING,
                       std::int32_t learning_iteration = -1,
                       const Eigen::VectorXd& E = Eigen::VectorXd());

  // A record of trial k for a served plant. `received`: when it arrived (the update time is
  // measured from the arrival of the second record of a pair). Never throws except
  // std::bad_alloc.
  Outcome onPlantTrial(
      const ilc::PlantTrial& trial,
      std::chrono::steady_clock::time_point received = std::chrono::steady_clock::now());
  Outcome onEstimateTrial(
      const ilc::EstimateTrial& estimate,
      std::chrono::steady_clock::time_point received = std::chrono::steady_clock::now());

  bool serves(std::uint32_t plant) const noexcept { return plants_.count(plant) != 0; }
  // The iteration whose records the learner waits for (= that of the newest input it
  // returned), or -1 when `plant` is not served. Never throws.
  std::int32_t iteration(std::uint32_t plant) const noexcept;
  // U_i of `plant`, the input of its current learning iteration (N values); empty when not
  // served. (An adjoint trial's input is law.adjointInput(U_i, pendingError).)
  Eigen::VectorXd input(std::uint32_t plant) const;
  // What the trial the learner waits for is for, and the learning iteration i it belongs to
  // (TRIAL_LEARNING, -1 when not served).
  ilc::TrialPurpose purpose(std::uint32_t plant) const noexcept;
  std::int32_t learningIteration(std::uint32_t plant) const noexcept;
  // E of learning trial i while the learner waits for its adjoint trial; else empty.
  Eigen::VectorXd pendingError(std::uint32_t plant) const;

  int samples() const noexcept { return N_; }
  double sampleTime() const noexcept { return T_; }
  // The constructor's design (that of every plant without one of its own).
  double inputLimit() const noexcept { return design_->u_max; }
  const LearningLaw& law() const noexcept { return *design_->law; }
  // The design `plant` learns with.
  const LearningLaw& law(std::uint32_t plant) const noexcept { return *designOf(plant).law; }
  double inputLimit(std::uint32_t plant) const noexcept { return designOf(plant).u_max; }
  // The plants served, in increasing order.
  std::vector<std::uint32_t> plants() const;
  const Eigen::VectorXd& refOut() const noexcept { return design_->ref_out; }
  const Eigen::VectorXd& refOut(std::uint32_t plant) const noexcept {
    return designOf(plant).ref_out;
  }

 private:
  // What one ILC design fixes: its update, r(1) .. r(N), the input limit.
  struct Design {
    int N = 0;
    double T = 0.0;
    double u_max = 0.0;  // the feed-forward limit: controller.ilc_max, or u_max
    const char* u_max_key = "controller.u_max";
    std::shared_ptr<const LearningLaw> law;
    Eigen::VectorXd ref_out;
  };
  static std::shared_ptr<const Design> design(const ExperimentConfig& cfg);
  // IlcInput{plant, trial, T, u, purpose, learning_iteration}.
  ilc::IlcInput message(std::uint32_t plant, std::int32_t trial, const Eigen::VectorXd& u,
                        ilc::TrialPurpose purpose, std::int32_t learning_iteration) const;
  const Design& designOf(std::uint32_t plant) const noexcept;

  struct PlantState {
    std::int32_t iteration = 0;  // the trial whose records the learner waits for
    ilc::TrialPurpose purpose = ilc::TRIAL_LEARNING;  // that trial's
    std::int32_t learning_iteration = 0;              // i, that trial's
    Eigen::VectorXd U;                                // U_i
    Eigen::VectorXd pending_E;  // E of learning trial i, while its adjoint trial is awaited
    std::optional<ilc::PlantTrial> plant_trial;
    std::optional<ilc::EstimateTrial> estimate_trial;
    std::uint32_t held_attempt = 0;      // the attempt the held records belong to; 0: none
    std::uint32_t consumed_attempt = 0;  // the attempt at `iteration` learnt from or refused
  };

  // Trial number check shared by both records; fills `out` and returns null when ignored.
  PlantState* stateFor(std::uint32_t plant, std::int32_t trial, std::uint32_t attempt,
                       Outcome& out);
  // Records of `attempt` are held from now on (a newer one drops the older one's).
  static void hold(PlantState& s, std::uint32_t attempt);
  // Both records held: check them, update, or refuse.
  Outcome tryUpdate(std::uint32_t plant, PlantState& s,
                    std::chrono::steady_clock::time_point received);

  std::shared_ptr<const Design> design_;  // the constructor's
  std::map<std::uint32_t, std::shared_ptr<const Design>> own_designs_;
  int N_ = 0;
  double T_ = 0.0;
  std::map<std::uint32_t, PlantState> plants_;
};

}  // namespace flexarm::learner
