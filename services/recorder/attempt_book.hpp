#pragma once
// AttemptBook: what became of every attempt at one plant's trials, and the trial rows that
// follow from it. No DDS, no SQL: it says which attempt and trial rows to write.
//
// An attempt (trial, attempt) is known once anything of it was seen: a loop sample, a
// control or state, or a record. Its status (the attempt table, see run_database.hpp):
//   aborted     its PlantTrial says aborted
//   used        the newest attempt of the trial that is completed (PlantTrial) and has its
//               EstimateTrial; for the identification trial -1 the newest completed one
//   completed   completed, not the used one (a later completed attempt replaced it, or its
//               EstimateTrial has not come)
//   incomplete  no PlantTrial (yet)
// reason: the PlantTrial's reason ('' without one). Statuses change as records arrive (an
// attempt that was used becomes completed when a newer one has both records).
//
// The trial row of trial k >= 0 comes from its used attempt (trial.attempt):
//   e(t) = r(t) - y(t), t = 1 .. N, r = sampleSCurve(cfg.reference, T).angle
//   max_error_* = max_t |e(t)|,  rms_error_* = sqrt(1/N sum_t e(t)^2)   (trialErrors of
//   common/ilc/trial_metrics.hpp, as the supervisor computes them; NaN, stored NULL, when a
//   series is not N + 1 finite values)
//   (y = PlantTrial.theta_a_encoder for *_encoder, EstimateTrial.theta_a_hat for *_estimate)
//   start_ns, end_ns: the used PlantTrial's; samples: N
//   ratio = max_error_encoder / max_error_encoder of trial 0's row (NaN until trial 0 has
//           one, or when that is not a positive number); every row's ratio is rewritten
//           when trial 0's row changes.
// It is rewritten whenever the used attempt changes. The series are kept in memory only
// until the attempt has both records; a record stored before this book was made (a
// restarted recorder, resume()) is read back through the SeriesSource when needed.
//
// Never throws except std::bad_alloc and what the SeriesSource throws. Not thread-safe.
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "protocol/trial_follower.hpp"
#include "recorder_db/run_rows.hpp"

namespace flexarm::recorder {

class AttemptBook {
 public:
  enum class Series { kEncoder, kEstimate };  // PlantTrial.theta_a_encoder, EstimateTrial.theta_a_hat
  // The series of a record stored earlier, from the database.
  using SeriesSource =
      std::function<std::vector<double>(const protocol::AttemptId& id, Series which)>;

  // What to write because of one call, in order.
  struct Changes {
    std::vector<recorder_db::AttemptRow> attempts;  // new or changed statuses
    std::vector<recorder_db::TrialRow> trial_rows;  // new rows, other attempts, new ratios
    std::vector<std::string> notes;                 // worth a log line
  };

  // `reference`: r(0) .. r(N), N = reference.size() - 1 >= 1.
  AttemptBook(std::uint32_t plant, Eigen::VectorXd reference, SeriesSource source);

  // The book of a database that holds rows already (a restarted recorder): the attempts
  // with their statuses as written, which records are stored, the trial rows. Returns the
  // rows whose status or trial row the rules above give differently (a recorder stopped
  // between writing a record and its consequences).
  struct Stored {
    std::vector<recorder_db::AttemptRow> attempts;
    std::vector<recorder_db::PlantTrialRow> plant_trials;
    std::vector<recorder_db::EstimateTrialRow> estimate_trials;
    std::vector<recorder_db::CommandTrialRow> command_trials;
    std::vector<recorder_db::TrialRow> trial_rows;
  };
  Changes resume(const Stored& stored);

  // Something of the attempt arrived (a sample, a control, a state): it is known.
  Changes seen(const protocol::AttemptId& id);
  // The attempt's PlantTrial (stored, or already in the database: then the series only
  // fills what a resumed book lacks).
  Changes plantRecord(const protocol::AttemptId& id, bool completed, const std::string& reason,
                      std::uint64_t start_ns, std::uint64_t end_ns,
                      std::vector<double> theta_a_encoder);
  Changes estimateRecord(const protocol::AttemptId& id, std::vector<double> theta_a_hat);
  Changes commandRecord(const protocol::AttemptId& id);

  // Whether anything of the attempt was seen.
  bool known(const protocol::AttemptId& id) const noexcept { return attempts_.count(id) != 0; }
  bool hasPlantRecord(const protocol::AttemptId& id) const noexcept;
  bool hasEstimateRecord(const protocol::AttemptId& id) const noexcept;
  bool hasCommandRecord(const protocol::AttemptId& id) const noexcept;
  // The used attempt of `trial`; nullopt when it has none.
  std::optional<std::uint32_t> used(std::int32_t trial) const noexcept;
  // "used", "completed", "aborted", "incomplete"; "" for an attempt not known.
  std::string status(const protocol::AttemptId& id) const;
  // Every attempt known, in (trial, attempt) order.
  std::vector<protocol::AttemptId> attempts() const;
  // The trial rows, by iteration.
  const std::map<std::int32_t, recorder_db::TrialRow>& trialRows() const noexcept {
    return rows_;
  }

 private:
  struct Attempt {
    bool plant = false;  // its PlantTrial is stored
    bool completed = false;
    std::string reason;
    std::uint64_t start_ns = 0, end_ns = 0;
    bool estimate = false;  // its EstimateTrial is stored
    bool command = false;   // its CommandTrial is stored
    // The series for the trial row, while the attempt lacks one of its records.
    std::optional<std::vector<double>> encoder, estimate_series;
    std::string written_status, written_reason;  // as in the attempt table ("" not yet)
  };

  // Statuses and the trial row of `trial` by the rules above; the differences into `c`.
  void evaluate(std::int32_t trial, Changes& c);
  recorder_db::TrialRow trialRow(const protocol::AttemptId& id, Attempt& a);
  std::vector<double> series(const protocol::AttemptId& id, std::optional<std::vector<double>>& kept,
                             Series which);
  // Every row's ratio against trial 0's row; the rows that changed into `c`.
  void refreshRatios(Changes& c);
  double ratioOf(double max_error_encoder) const;

  std::uint32_t plant_;
  Eigen::VectorXd reference_;
  SeriesSource source_;
  std::map<protocol::AttemptId, Attempt> attempts_;
  std::map<std::int32_t, recorder_db::TrialRow> rows_;
};

}  // namespace flexarm::recorder
