// RecorderCore without DDS: rows in a temporary database keyed by (plant, trial, attempt),
// attempts kept apart and their statuses, records in any order, a restarted recorder,
// validation, trial rows and ratios.
#include "recorder/recorder_core.hpp"

#include <gtest/gtest.h>

#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "protocol/trial_control.hpp"
#include "reference/s_curve.hpp"

namespace flexarm::recorder {
namespace {

using recorder_db::AttemptRow;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// N = 1.0 / 0.1 = 10 samples; S-curve to 1 rad, at rest for 0.2 s, 0.4 s of +a and -a.
// K = ilc.iterations = 20 (the default); identification: 100 s / 0.1 s = 1000 samples.
ExperimentConfig smallConfig() {
  ExperimentConfig cfg;
  cfg.sample_time = 0.1;
  cfg.reference.final_angle = 1.0;
  cfg.reference.rest_before = 0.2;
  cfg.reference.accel_time = 0.4;
  cfg.reference.duration = 1.0;
  return cfg;
}

constexpr int kN = 10;
constexpr int kK = 20;

Eigen::VectorXd reference() { return sampleSCurve(smallConfig().reference, 0.1).angle; }

// y(t) = r(t) - e(t): the trial's error is e by construction (t = 0 excluded from metrics).
std::vector<double> withError(const std::vector<double>& e) {
  const Eigen::VectorXd r = reference();
  std::vector<double> y(kN + 1);
  for (int t = 0; t <= kN; ++t) y[t] = r(t) - e[t];
  return y;
}

// Error of the arm encoder: a large e(0) that must not count, then 0.1, -0.3, 0.2 at t = 1..3
// (times `scale`): max |e| = 0.3 scale.
std::vector<double> encoderError(double scale) {
  std::vector<double> e(kN + 1, 0.0);
  e[0] = 5.0;
  e[1] = 0.1 * scale;
  e[2] = -0.3 * scale;
  e[3] = 0.2 * scale;
  return e;
}

// Error of the estimate: 0.05 at t = 3, -0.02 at t = 7.
std::vector<double> estimateError() {
  std::vector<double> e(kN + 1, 0.0);
  e[3] = 0.05;
  e[7] = -0.02;
  return e;
}

// A completed PlantTrial; theta_m(t) = 0.01 t + attempt (tells the attempts' rows apart).
ilc::PlantTrial plantTrial(std::int32_t trial, double scale, std::uint32_t attempt = 1) {
  ilc::PlantTrial t;
  t.plant_id(0);
  t.trial(trial);
  t.attempt(attempt);
  t.outcome(ilc::TRIAL_COMPLETED);
  t.start_ns(1'000'000 * attempt + 10 * static_cast<std::uint64_t>(trial));
  t.end_ns(t.start_ns() + 500'000);
  std::vector<double> theta_m(kN + 1), acc(kN + 1), u(kN);
  for (int i = 0; i <= kN; ++i) {
    theta_m[i] = 0.01 * i + attempt;
    acc[i] = -0.5 * i;
  }
  for (int i = 0; i < kN; ++i) u[i] = 0.1 * i + attempt;
  t.theta_m(theta_m);
  t.arm_acc(acc);
  t.theta_a_encoder(withError(encoderError(scale)));
  t.u(u);
  return t;
}

// An aborted PlantTrial after `samples` samples.
ilc::PlantTrial abortedTrial(std::int32_t trial, std::uint32_t attempt, std::size_t samples,
                             const std::string& reason) {
  ilc::PlantTrial t = plantTrial(trial, 1.0, attempt);
  t.outcome(ilc::TRIAL_ABORTED);
  t.reason(reason);
  t.theta_m().resize(samples);
  t.arm_acc().resize(samples);
  t.theta_a_encoder().resize(samples);
  t.u().resize(samples > 0 ? samples - 1 : 0);
  return t;
}

ilc::EstimateTrial estimateTrial(std::int32_t trial, std::uint32_t attempt = 1) {
  ilc::EstimateTrial e;
  e.plant_id(0);
  e.trial(trial);
  e.attempt(attempt);
  e.estimator("accelerometer");
  e.theta_a_hat(withError(estimateError()));
  e.missing({4, 6});
  return e;
}

// A live sample of attempt `attempt`, stamped 5000 + 1000 (attempt - 1) + index.
ilc::SensorSample sensor(std::int32_t trial, std::uint32_t index, double theta_m,
                         std::uint32_t attempt = 1, std::uint32_t plant = 0) {
  ilc::SensorSample s;
  s.plant_id(plant);
  s.trial(trial);
  s.attempt(attempt);
  s.index(index);
  s.stamp_ns(5000 + 1000 * (attempt - 1) + index);
  s.theta_m(theta_m);
  s.arm_acc(1.5);
  s.theta_a_encoder(0.25);
  return s;
}

ilc::ActuatorCommand command(std::int32_t trial, std::uint32_t index, double u,
                             std::uint32_t attempt = 1) {
  ilc::ActuatorCommand c;
  c.plant_id(0);
  c.trial(trial);
  c.attempt(attempt);
  c.index(index);
  c.sensor_stamp_ns(5000 + 1000 * (attempt - 1) + index);
  c.u_fb(u);
  c.u_ilc(0.0);
  c.u(u);
  return c;
}

// The controller's record of an attempt: the command for sample t answers the sample of
// sensor() (stamped 5000 + 1000 (attempt - 1) + t), with u = 0.5 t; `skipped` samples got none.
ilc::CommandTrial commandTrial(std::int32_t trial, std::uint32_t attempt = 1,
                               std::vector<std::uint32_t> skipped = {}) {
  ilc::CommandTrial c;
  c.plant_id(0);
  c.trial(trial);
  c.attempt(attempt);
  std::vector<std::uint64_t> stamp(kN);
  std::vector<double> u_fb(kN), u_ilc(kN), u(kN);
  for (int t = 0; t < kN; ++t) {
    stamp[t] =
        5000 + 1000 * static_cast<std::uint64_t>(attempt - 1) + static_cast<std::uint64_t>(t);
    u_fb[t] = 0.25 * t;
    u_ilc[t] = 0.25 * t;
    u[t] = 0.5 * t;
  }
  for (std::uint32_t t : skipped) stamp[t] = u_fb[t] = u_ilc[t] = u[t] = 0;
  c.sensor_stamp_ns(stamp);
  c.u_fb(u_fb);
  c.u_ilc(u_ilc);
  c.u(u);
  return c;
}

ilc::TrialControl control(std::int32_t trial, ilc::TrialCommandKind kind,
                          std::uint32_t attempt = 1) {
  return protocol::trialControl(0, protocol::AttemptId{trial, attempt}, kind, kN);
}

ilc::TrialState state(std::int32_t trial, std::uint32_t attempt, ilc::TrialPhase phase,
                      std::uint32_t index = 0) {
  ilc::TrialState st;
  st.plant_id(0);
  st.trial(trial);
  st.attempt(attempt);
  st.phase(phase);
  st.index(index);
  return st;
}

ilc::IlcInput input(std::int32_t iteration, double value) {
  ilc::IlcInput in;
  in.plant_id(0);
  in.iteration(iteration);
  in.sample_time(0.1);
  in.u(std::vector<double>(kN, value));
  return in;
}

std::string text(const Received& r) { return r.rejection.topic + ": " + r.rejection.text(); }

class RecorderCoreTest : public ::testing::Test {
 protected:
  RecorderCoreTest()
      : path_(std::filesystem::path(::testing::TempDir()) /
              ("recorder_core_" + std::to_string(::getpid()) + "_" +
               ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".sqlite")) {
    removeFiles();
    db_ = std::make_unique<recorder_db::RunDatabase>(path_.string());
    core_ = std::make_unique<RecorderCore>(*db_, smallConfig(), std::set<std::uint32_t>{0});
  }
  ~RecorderCoreTest() override {
    core_.reset();
    db_.reset();
    removeFiles();
  }
  void removeFiles() {
    for (const char* suffix : {"", "-wal", "-shm"})
      std::filesystem::remove(path_.string() + suffix);
  }
  // A recorder restarted on the same database.
  void restart(int iterations = -1) {
    db_->flush();
    core_.reset();
    core_ =
        std::make_unique<RecorderCore>(*db_, smallConfig(), std::set<std::uint32_t>{0}, iterations);
  }
  // Every message must be stored (or be a replay of what is).
  void stored(const Received& r) {
    EXPECT_TRUE(r.verdict == Verdict::kStored || r.verdict == Verdict::kAlreadyStored) << text(r);
  }
  void rejected(const Received& r, const std::string& field, const std::string& value) {
    EXPECT_EQ(r.verdict, Verdict::kRejected);
    EXPECT_EQ(r.rejection.field, field) << text(r);
    EXPECT_EQ(r.rejection.value, value) << text(r);
    EXPECT_FALSE(r.rejection.topic.empty());
  }

  std::filesystem::path path_;
  std::unique_ptr<recorder_db::RunDatabase> db_;
  std::unique_ptr<RecorderCore> core_;
};

TEST_F(RecorderCoreTest, SamplesOfEveryTopicLandInTheDatabase) {
  EXPECT_EQ(core_->onSensor(sensor(2, 3, 0.75, 2)).verdict, Verdict::kStored);
  EXPECT_EQ(core_->onCommand(command(2, 3, 0.5, 2)).verdict, Verdict::kStored);
  ilc::ArmAngleEstimate a;
  a.plant_id(0);
  a.trial(2);
  a.attempt(2);
  a.index(3);
  a.theta_a_hat(0.125);
  EXPECT_EQ(core_->onArmEstimate(a).verdict, Verdict::kStored);
  EXPECT_EQ(core_->onIlcInput(input(2, 0.5)).verdict, Verdict::kStored);
  EXPECT_EQ(core_->onTrialControl(control(2, ilc::TRIAL_RESET, 2), 77).verdict, Verdict::kStored);
  EXPECT_EQ(core_->onTrialState(state(2, 2, ilc::PHASE_READY), 78).verdict, Verdict::kStored);
  ilc::ServiceStatus status;
  status.role(ilc::ROLE_LEARNER);
  status.plant_id(4);  // status rows are kept for every plant
  status.stamp_ns(99);
  status.ready_trial(3);
  status.last_error("none");
  EXPECT_EQ(core_->onStatus(status).verdict, Verdict::kStored);
  EXPECT_EQ(core_->onEstimateTrial(estimateTrial(2, 2)).verdict, Verdict::kStored);
  core_->writeMeta({"/tmp/x.yaml", "sample_time: 0.1\n", 42, "2026-01-01T00:00:00Z", 17});
  db_->flush();

  // Read back through a second connection: the rows are committed to the file.
  recorder_db::RunDatabase reader(path_.string());
  EXPECT_EQ(reader.sensor_rows(0, 2, 2),
            (std::vector<recorder_db::SensorRow>{{0, 2, 2, 3, 6003, 0.75, 1.5, 0.25}}));
  EXPECT_EQ(reader.command_rows(0, 2, 2),
            (std::vector<recorder_db::CommandRow>{{0, 2, 2, 3, 6003, 0.5, 0.0, 0.5}}));
  // The live estimate, with the other indices filled from the EstimateTrial.
  const auto estimates = reader.estimate_rows(0, 2, 2);
  ASSERT_EQ(estimates.size(), static_cast<std::size_t>(kN + 1));
  EXPECT_EQ(estimates[3], (recorder_db::EstimateRow{0, 2, 2, 3, 0.125}));
  EXPECT_EQ(reader.count("ilc_input", 0, 2), kN);
  EXPECT_EQ(reader.control_rows(),
            (std::vector<recorder_db::ControlRow>{{77, 0, 2, 2, "reset", kN, "learning", 2}}));
  EXPECT_EQ(reader.trial_state_rows(),
            (std::vector<recorder_db::TrialStateRow>{{78, 0, 2, 2, "ready", 0}}));
  ASSERT_EQ(reader.status_rows().size(), 1u);
  EXPECT_EQ(reader.status_rows()[0].role, "learner");
  EXPECT_EQ(reader.status_rows()[0].plant_id, 4u);
  EXPECT_EQ(
      reader.estimate_trial_rows(0),
      (std::vector<recorder_db::EstimateTrialRow>{{0, 2, 2, "accelerometer", kN + 1, 2, "4,6"}}));
  EXPECT_EQ(reader.count("trial_estimate", 0, 2, 2), kN + 1);
  // Seen, no PlantTrial: incomplete.
  EXPECT_EQ(reader.attempt_rows(0), (std::vector<AttemptRow>{{0, 2, 2, "incomplete", ""}}));
  EXPECT_EQ(reader.meta("config_path"), std::optional<std::string>("/tmp/x.yaml"));
  EXPECT_EQ(reader.meta("config"), std::optional<std::string>("sample_time: 0.1\n"));
  EXPECT_EQ(reader.meta("seed"), std::optional<std::string>("42"));
  EXPECT_EQ(reader.meta("started_at"), std::optional<std::string>("2026-01-01T00:00:00Z"));
  EXPECT_EQ(reader.meta("domain"), std::optional<std::string>("17"));
  EXPECT_EQ(reader.meta("samples"), std::optional<std::string>("10"));
  EXPECT_EQ(reader.meta("iterations"), std::optional<std::string>("20"));
  EXPECT_EQ(core_->counts().stored, 8u);
  EXPECT_EQ(core_->counts().rejected, 0u);
}

// Attempt 1 of trial 3 ran 4 samples and was aborted; attempt 2 completed. The trial row
// comes from attempt 2; attempt 1's rows are all still there, marked aborted with its reason.
TEST_F(RecorderCoreTest, AnAbortedAttemptStaysBesideTheCompletedRepeat) {
  stored(core_->onTrialControl(control(3, ilc::TRIAL_START, 1), 1));
  for (std::uint32_t t = 0; t < 4; ++t) stored(core_->onSensor(sensor(3, t, 10.0 + t, 1)));
  for (std::uint32_t t = 0; t < 3; ++t) stored(core_->onCommand(command(3, t, 1.0, 1)));
  Received r = core_->onPlantTrial(abortedTrial(3, 1, 4, "command timeout"));
  stored(r);
  EXPECT_TRUE(r.trial_rows.empty());
  ASSERT_EQ(r.notes.size(), 1u);
  EXPECT_NE(r.notes[0].find("trial 3 attempt 1 is aborted (command timeout)"), std::string::npos)
      << r.notes[0];
  EXPECT_EQ(core_->onEstimateTrial(estimateTrial(3, 1)).trial_rows, std::vector<std::int32_t>{});

  // The repeat: the same indices again, in attempt 2 (not duplicates of attempt 1's).
  stored(core_->onTrialControl(control(3, ilc::TRIAL_RESET, 2), 2));
  stored(core_->onTrialControl(control(3, ilc::TRIAL_START, 2), 3));
  for (std::uint32_t t = 0; t <= kN; ++t)
    EXPECT_EQ(core_->onSensor(sensor(3, t, 20.0 + t, 2)).verdict, Verdict::kStored) << t;
  stored(core_->onPlantTrial(plantTrial(3, 0.5, 2)));
  r = core_->onEstimateTrial(estimateTrial(3, 2));
  EXPECT_EQ(r.trial_rows, std::vector<std::int32_t>{3});

  const auto rows = db_->trial_rows(0);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].iteration, 3);
  EXPECT_EQ(rows[0].attempt, 2u);
  EXPECT_EQ(rows[0].start_ns, 2'000'030u);              // attempt 2's PlantTrial
  EXPECT_NEAR(rows[0].max_error_encoder, 0.15, 1e-12);  // 0.3 x 0.5
  EXPECT_EQ(db_->attempt_rows(0), (std::vector<AttemptRow>{{0, 3, 1, "aborted", "command timeout"},
                                                           {0, 3, 2, "used", ""}}));
  // Attempt 1: its 4 live sensor rows (the aborted record's 4 samples filled nothing more),
  // its 3 commands, its aborted record and its estimate.
  const auto first = db_->sensor_rows(0, 3, 1);
  ASSERT_EQ(first.size(), 4u);
  for (std::uint32_t t = 0; t < 4; ++t) EXPECT_EQ(first[t].theta_m, 10.0 + t);
  EXPECT_EQ(db_->count("command", 0, 3, 1), 3);
  EXPECT_EQ(db_->count("applied_input", 0, 3, 1), 3);
  EXPECT_EQ(db_->count("trial_estimate", 0, 3, 1), kN + 1);
  ASSERT_EQ(db_->plant_trial_rows(0).size(), 2u);
  EXPECT_EQ(db_->plant_trial_rows(0)[0].outcome, "aborted");
  // Attempt 2: its own live rows; the used attempt is what readers without an attempt get.
  const auto second = db_->sensor_rows(0, 3);
  ASSERT_EQ(second.size(), static_cast<std::size_t>(kN + 1));
  for (std::uint32_t t = 0; t <= kN; ++t) {
    EXPECT_EQ(second[t].attempt, 2u);
    EXPECT_EQ(second[t].theta_m, 20.0 + t);
  }
  EXPECT_EQ(db_->applied_input_rows(0, 3).at(0).u, 2.0);  // attempt 2's u(0) = 0 + 2
  EXPECT_EQ(core_->counts().rejected, 0u);
}

// A completed attempt 1 (used) is replaced by a completed attempt 2 (e.g. the learner refused
// attempt 1's input and the trial was repeated): 1 becomes 'completed', 2 'used', and the
// trial row is rewritten with attempt 2's numbers.
TEST_F(RecorderCoreTest, ALaterCompletedAttemptReplacesTheUsedOne) {
  stored(core_->onPlantTrial(plantTrial(5, 1.0, 1)));
  Received r = core_->onEstimateTrial(estimateTrial(5, 1));
  EXPECT_EQ(r.trial_rows, std::vector<std::int32_t>{5});
  ASSERT_EQ(db_->trial_rows(0).size(), 1u);
  EXPECT_EQ(db_->trial_rows(0)[0].attempt, 1u);
  EXPECT_NEAR(db_->trial_rows(0)[0].max_error_encoder, 0.3, 1e-12);
  EXPECT_EQ(db_->attempt_rows(0), (std::vector<AttemptRow>{{0, 5, 1, "used", ""}}));

  // Attempt 2's PlantTrial alone does not make it the used one: it has no estimate yet.
  r = core_->onPlantTrial(plantTrial(5, 0.25, 2));
  EXPECT_TRUE(r.trial_rows.empty());
  EXPECT_EQ(db_->attempt_rows(0),
            (std::vector<AttemptRow>{{0, 5, 1, "used", ""}, {0, 5, 2, "completed", ""}}));
  r = core_->onEstimateTrial(estimateTrial(5, 2));
  EXPECT_EQ(r.trial_rows, std::vector<std::int32_t>{5});
  ASSERT_FALSE(r.notes.empty());
  EXPECT_NE(r.notes[0].find("trial 5 attempt 1 is replaced by a later attempt"), std::string::npos)
      << r.notes[0];
  EXPECT_EQ(db_->attempt_rows(0),
            (std::vector<AttemptRow>{{0, 5, 1, "completed", ""}, {0, 5, 2, "used", ""}}));
  const auto rows = db_->trial_rows(0);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].attempt, 2u);
  EXPECT_EQ(rows[0].start_ns, 2'000'050u);
  EXPECT_NEAR(rows[0].max_error_encoder, 0.075, 1e-12);  // 0.3 x 0.25
  EXPECT_EQ(core_->book(0)->used(5), std::optional<std::uint32_t>(2));
  // Both attempts' records and rows stay.
  EXPECT_EQ(db_->count("sensor", 0, 5, 1), kN + 1);
  EXPECT_EQ(db_->count("sensor", 0, 5, 2), kN + 1);
  EXPECT_EQ(db_->sensor_rows(0, 5, 1)[0].theta_m, 1.0);
  EXPECT_EQ(db_->sensor_rows(0, 5)[0].theta_m, 2.0);
}

// The records of an attempt may come before its live samples and before its controls, in
// any order: every one of the 24 orders of {PlantTrial, EstimateTrial, CommandTrial, the
// controls and live samples} ends with the same rows (one trial per order, K = 30).
TEST_F(RecorderCoreTest, RecordsBeforeLiveSamplesAndControlsInAnyOrder) {
  restart(30);
  std::vector<int> order = {0, 1, 2, 3};
  std::int32_t trial = 0;
  do {
    SCOPED_TRACE("trial " + std::to_string(trial));
    for (const int step : order) {
      switch (step) {
        case 0:
          stored(core_->onPlantTrial(plantTrial(trial, 1.0, 1)));
          break;
        case 1:
          stored(core_->onEstimateTrial(estimateTrial(trial, 1)));
          break;
        case 2:
          stored(core_->onCommandTrial(commandTrial(trial, 1, {5})));
          break;
        case 3:
          stored(core_->onTrialControl(control(trial, ilc::TRIAL_RESET), 1));
          stored(core_->onTrialControl(control(trial, ilc::TRIAL_START), 2));
          stored(core_->onSensor(sensor(trial, 2, 77.0)));
          stored(core_->onCommand(command(trial, 2, 9.0)));
          break;
      }
    }
    // Sensor: N + 1 rows, index 2 live (its stamp, whatever came first: the live values
    // when it came before the record), the others filled (stamp 0).
    const auto s = db_->sensor_rows(0, trial, 1);
    ASSERT_EQ(s.size(), static_cast<std::size_t>(kN + 1));
    for (std::uint32_t t = 0; t <= kN; ++t) EXPECT_EQ(s[t].stamp_ns, t == 2 ? 5002u : 0u) << t;
    // Commands: the 9 samples the record answered (not 5), the live one at 2 whichever came
    // first.
    const auto c = db_->command_rows(0, trial, 1);
    ASSERT_EQ(c.size(), static_cast<std::size_t>(kN - 1));
    for (const auto& row : c) EXPECT_NE(row.idx, 5u);
    EXPECT_EQ(db_->count("estimate", 0, trial, 1), kN + 1);
    EXPECT_EQ(db_->attempt_rows(0).back(), (AttemptRow{0, trial, 1, "used", ""}));
    EXPECT_TRUE(core_->hasCommandRecord(0, trial));
    ++trial;
  } while (std::next_permutation(order.begin(), order.end()));
  EXPECT_EQ(trial, 24);
  const auto rows = db_->trial_rows(0);
  ASSERT_EQ(rows.size(), 24u);
  for (const auto& row : rows) {
    EXPECT_NEAR(row.max_error_encoder, 0.3, 1e-12) << row.iteration;
    EXPECT_NEAR(row.ratio, 1.0, 1e-12) << row.iteration;
  }
  EXPECT_EQ(core_->counts().rejected, 0u);
  // The live command of index 2 after the command record (12 of the 24 orders) finds its row
  // there: already stored. (The live sensor sample after the PlantTrial gives its row the
  // stamp: stored.)
  EXPECT_EQ(core_->counts().already_stored, 12u);
}

// A restarted recorder (a new core on the same database) gets the writers' history again:
// the records and controls of earlier attempts are counted as already stored, not rejected,
// and change nothing. Trial 1's attempt 1 was completed and used, then refused by the learner;
// its repeat (attempt 2) after the restart stores its own rows beside attempt 1's, and
// replaces it as the used attempt. Trial 2's PlantTrial came before the restart, its
// EstimateTrial after: the trial row is made from the stored sensor rows.
TEST_F(RecorderCoreTest, ARestartedRecorderCountsReplaysAndStoresTheRepeat) {
  for (std::int32_t k = 0; k <= 1; ++k) {
    stored(core_->onTrialControl(control(k, ilc::TRIAL_START), 1));
    for (std::uint32_t t = 0; t <= kN; ++t) stored(core_->onSensor(sensor(k, t, 30.0 + t)));
    stored(core_->onPlantTrial(plantTrial(k, k == 0 ? 1.0 : 0.5)));
    stored(core_->onEstimateTrial(estimateTrial(k)));
    stored(core_->onCommandTrial(commandTrial(k)));
  }
  stored(core_->onPlantTrial(plantTrial(2, 0.25)));
  ASSERT_EQ(core_->highestTrialRow(0), 1);
  restart();
  EXPECT_EQ(core_->counts().resumed_rows, 2u);
  EXPECT_EQ(core_->highestTrialRow(0), 1);
  EXPECT_EQ(core_->book(0)->used(1), std::optional<std::uint32_t>(1));

  // The history, replayed.
  for (std::int32_t k = 0; k <= 1; ++k) {
    EXPECT_EQ(core_->onTrialControl(control(k, ilc::TRIAL_START), 50).verdict,
              Verdict::kAlreadyStored);
    EXPECT_EQ(core_->onPlantTrial(plantTrial(k, k == 0 ? 1.0 : 0.5)).verdict,
              Verdict::kAlreadyStored);
    EXPECT_EQ(core_->onEstimateTrial(estimateTrial(k)).verdict, Verdict::kAlreadyStored);
    EXPECT_EQ(core_->onCommandTrial(commandTrial(k)).verdict, Verdict::kAlreadyStored);
  }
  EXPECT_EQ(core_->counts().already_stored, 8u);
  EXPECT_EQ(core_->counts().rejected, 0u);
  EXPECT_EQ(core_->counts().trial_rows, 0u) << "a replay writes no trial row";
  EXPECT_EQ(db_->control_rows().size(), 2u);

  // Trial 2's estimate: the row from the stored PlantTrial's sensor rows (0.3 x 0.25).
  Received r = core_->onEstimateTrial(estimateTrial(2));
  EXPECT_EQ(r.verdict, Verdict::kStored);
  EXPECT_EQ(r.trial_rows, std::vector<std::int32_t>{2});
  EXPECT_NEAR(db_->trial_rows(0).at(2).max_error_encoder, 0.075, 1e-12);
  EXPECT_NEAR(db_->trial_rows(0).at(2).ratio, 0.25, 1e-12);  // against trial 0's from before

  // The repeat of trial 1: other values at the same indices.
  stored(core_->onTrialControl(control(1, ilc::TRIAL_RESET, 2), 60));
  stored(core_->onTrialControl(control(1, ilc::TRIAL_START, 2), 61));
  for (std::uint32_t t = 0; t <= kN; ++t)
    EXPECT_EQ(core_->onSensor(sensor(1, t, 40.0 + t, 2)).verdict, Verdict::kStored);
  stored(core_->onPlantTrial(plantTrial(1, 0.125, 2)));
  r = core_->onEstimateTrial(estimateTrial(1, 2));
  EXPECT_EQ(r.trial_rows, std::vector<std::int32_t>{1});
  // No stale rows: attempt 2 holds only its own values, attempt 1 kept its own.
  for (const auto& row : db_->sensor_rows(0, 1, 2)) EXPECT_EQ(row.theta_m, 40.0 + row.idx);
  for (const auto& row : db_->sensor_rows(0, 1, 1)) EXPECT_EQ(row.theta_m, 30.0 + row.idx);
  EXPECT_EQ(db_->command_rows(0, 1, 2).size(), 0u) << "attempt 1's commands are not attempt 2's";
  EXPECT_EQ(db_->attempt_rows(0), (std::vector<AttemptRow>{{0, 0, 1, "used", ""},
                                                           {0, 1, 1, "completed", ""},
                                                           {0, 1, 2, "used", ""},
                                                           {0, 2, 1, "used", ""}}));
  const auto rows = db_->trial_rows(0);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1].attempt, 2u);
  EXPECT_NEAR(rows[1].max_error_encoder, 0.0375, 1e-12);
  EXPECT_EQ(core_->missingTrials(0, 2), std::vector<std::int32_t>{});
  EXPECT_EQ(core_->missingTrials(0, 4), (std::vector<std::int32_t>{3, 4}));
  EXPECT_EQ(core_->counts().rejected, 0u);
}

// The identification trial (kIdentificationTrial = -1) is stored like any trial with its own
// sample count, N_id = identification.duration / T = 100 s / 0.1 s = 1000 here, and gets no
// trial row; its newest completed attempt is 'used' (it has no estimate). Samples beyond
// N_id, and trial -1 when the duration is unusable, are refused.
TEST_F(RecorderCoreTest, StoresTheIdentificationTrialWithItsOwnSampleCount) {
  constexpr int kNid = 1000;
  EXPECT_EQ(core_->identificationSamples(), kNid);
  ilc::TrialControl reset = control(kIdentificationTrial, ilc::TRIAL_RESET);
  reset.samples(kNid);
  EXPECT_EQ(core_->onTrialControl(reset, 1).verdict, Verdict::kStored);
  EXPECT_EQ(core_->onSensor(sensor(kIdentificationTrial, 0, 0.0)).verdict, Verdict::kStored);
  EXPECT_EQ(core_->onSensor(sensor(kIdentificationTrial, 900, 1.5)).verdict, Verdict::kStored);
  rejected(core_->onSensor(sensor(kIdentificationTrial, kNid + 1, 0.0)), "index", "1001");
  // Attempt 1 aborted after 3 samples, attempt 2 completed.
  ilc::PlantTrial first = abortedTrial(kIdentificationTrial, 1, 3, "driver failure");
  stored(core_->onPlantTrial(first));
  ilc::PlantTrial record = plantTrial(0, 1.0, 2);
  record.trial(kIdentificationTrial);
  record.theta_m(std::vector<double>(kNid + 1, 0.5));
  record.arm_acc(std::vector<double>(kNid + 1, 0.0));
  record.theta_a_encoder(std::vector<double>(kNid + 1, 0.1));
  record.u(std::vector<double>(kNid, 0.75));
  const Received r = core_->onPlantTrial(record);
  EXPECT_EQ(r.verdict, Verdict::kStored) << text(r);
  EXPECT_TRUE(r.trial_rows.empty());
  EXPECT_EQ(db_->attempt_rows(0), (std::vector<AttemptRow>{{0, -1, 1, "aborted", "driver failure"},
                                                           {0, -1, 2, "used", ""}}));
  EXPECT_EQ(db_->count("applied_input", 0, kIdentificationTrial, 2), kNid);
  EXPECT_EQ(db_->count("sensor", 0, kIdentificationTrial, 2), kNid + 1);
  EXPECT_EQ(db_->sensor_rows(0, kIdentificationTrial, 1).back().theta_m, 1.5)
      << "attempt 1's live row 900";
  // What tools/identify reads: the used attempt's rows.
  EXPECT_EQ(db_->sensor_rows(0, kIdentificationTrial).size(), static_cast<std::size_t>(kNid + 1));
  EXPECT_EQ(db_->applied_input_rows(0, kIdentificationTrial).at(0).u, 0.75);
  EXPECT_EQ(db_->count("trial", 0, kIdentificationTrial), 0);
  EXPECT_EQ(core_->onTrialControl(control(0, ilc::TRIAL_RESET), 4).verdict, Verdict::kStored);

  ExperimentConfig unusable = smallConfig();
  unusable.identification.duration = 1.05;  // not a multiple of 0.1 s
  RecorderCore other(*db_, unusable, {0});
  EXPECT_EQ(other.identificationSamples(), 0);
  const Received refused = other.onSensor(sensor(kIdentificationTrial, 0, 0.0));
  EXPECT_EQ(refused.verdict, Verdict::kRejected);
  EXPECT_EQ(refused.rejection.field, "trial");
  EXPECT_EQ(refused.rejection.value, "-1");
}

// A trial outside -1 .. K (it bounds what a stranger can make the recorder store) and
// attempt 0 are rejected naming the field and the value, on every topic.
TEST_F(RecorderCoreTest, TrialsOutsideTheRunAndAttemptZeroAreRejected) {
  rejected(core_->onSensor(sensor(kK + 1, 0, 0.0)), "trial", "21");
  rejected(core_->onSensor(sensor(-2, 0, 0.0)), "trial", "-2");
  rejected(core_->onSensor(sensor(0, 0, 0.0, 0)), "attempt", "0");
  rejected(core_->onCommand(command(kK + 1, 0, 0.0)), "trial", "21");
  rejected(core_->onCommand(command(0, 0, 0.0, 0)), "attempt", "0");
  rejected(core_->onPlantTrial(plantTrial(kK + 1, 1.0)), "trial", "21");
  rejected(core_->onPlantTrial(plantTrial(3, 1.0, 0)), "attempt", "0");
  rejected(core_->onEstimateTrial(estimateTrial(1000)), "trial", "1000");
  rejected(core_->onEstimateTrial(estimateTrial(3, 0)), "attempt", "0");
  rejected(core_->onCommandTrial(commandTrial(-7)), "trial", "-7");
  rejected(core_->onCommandTrial(commandTrial(2, 0)), "attempt", "0");
  rejected(core_->onTrialControl(control(kK + 1, ilc::TRIAL_START), 1), "trial", "21");
  rejected(core_->onTrialControl(control(2, ilc::TRIAL_START, 0), 1), "attempt", "0");
  ilc::TrialState st = state(kK + 5, 1, ilc::PHASE_RUNNING);
  rejected(core_->onTrialState(st, 2), "trial", "25");
  st.trial(2);
  st.attempt(0);
  rejected(core_->onTrialState(st, 2), "attempt", "0");
  // The learner's input for the trial after the last is U(K+1); nothing beyond.
  rejected(core_->onIlcInput(input(kK + 2, 0.5)), "iteration", "22");
  EXPECT_EQ(core_->onIlcInput(input(kK + 1, 0.5)).verdict, Verdict::kStored);
  EXPECT_EQ(core_->highestIlcInput(0), kK + 1);
  ilc::ServiceStatus status;
  status.role(ilc::ROLE_PLANT);
  status.ready_trial(kK + 2);
  rejected(core_->onStatus(status), "ready_trial", "22");
  EXPECT_EQ(core_->counts().rejected, 17u);
  EXPECT_EQ(core_->counts().stored, 1u);
  db_->flush();
  for (const char* table :
       {"sensor", "command", "plant_trial", "estimate_trial", "command_trial", "attempt"}) {
    for (std::int32_t k : {-7, -2, 0, 2, 3, kK + 1, 1000}) EXPECT_EQ(db_->count(table, 0, k), 0);
  }
  EXPECT_TRUE(db_->control_rows().empty());
  EXPECT_TRUE(db_->trial_state_rows().empty());
  // An idle plant reports trial -1 with attempt 0: stored, no attempt.
  st.trial(-1);
  st.attempt(0);
  st.phase(ilc::PHASE_IDLE);
  st.index(0);
  EXPECT_EQ(core_->onTrialState(st, 3).verdict, Verdict::kStored);
  EXPECT_TRUE(db_->attempt_rows(0).empty());
}

// Trial 1's row comes first (ratio NULL); trial 0 attempt 1 (max 0.3) gives ratios 1 and
// 0.075 / 0.3 = 0.25; trial 0's repeat, attempt 2 (max 0.15), rewrites its row and trial 1's
// ratio to 0.075 / 0.15 = 0.5.
TEST_F(RecorderCoreTest, RatiosAreRewrittenWhenTrialZerosRowChanges) {
  stored(core_->onPlantTrial(plantTrial(1, 0.25)));
  Received r = core_->onEstimateTrial(estimateTrial(1));
  EXPECT_EQ(r.trial_rows, std::vector<std::int32_t>{1});
  EXPECT_TRUE(std::isnan(db_->trial_rows(0).at(0).ratio));
  EXPECT_EQ(core_->highestTrialRow(0), 1);

  stored(core_->onEstimateTrial(estimateTrial(0)));
  r = core_->onPlantTrial(plantTrial(0, 1.0));
  EXPECT_EQ(r.trial_rows, (std::vector<std::int32_t>{0, 1}));
  auto rows = db_->trial_rows(0);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_DOUBLE_EQ(rows[0].ratio, 1.0);
  EXPECT_NEAR(rows[1].ratio, 0.25, 1e-12);

  stored(core_->onPlantTrial(plantTrial(0, 0.5, 2)));
  r = core_->onEstimateTrial(estimateTrial(0, 2));
  EXPECT_EQ(r.trial_rows, (std::vector<std::int32_t>{0, 1}));
  rows = db_->trial_rows(0);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].attempt, 2u);
  EXPECT_NEAR(rows[0].max_error_encoder, 0.15, 1e-12);
  EXPECT_DOUBLE_EQ(rows[0].ratio, 1.0);
  EXPECT_EQ(rows[1].attempt, 1u);
  EXPECT_NEAR(rows[1].ratio, 0.5, 1e-12);
  EXPECT_EQ(core_->trialRows(0), rows);
}

// Hand computation, e(t) for t = 1 .. N = 10 (t = 0 excluded):
//   encoder  e = 0.1, -0.3, 0.2, 0 ...: max 0.3, rms sqrt((0.01 + 0.09 + 0.04) / 10)
//   estimate e = 0, 0, 0.05, 0, 0, 0, -0.02, 0 ...: max 0.05, rms sqrt((0.0025 + 0.0004) / 10)
// Tolerance 1e-12: y = r - e and e = r - y lose at most a few ulps of r (|r| <= 1).
TEST_F(RecorderCoreTest, TrialRowMetricsMatchHandComputation) {
  EXPECT_EQ(core_->highestTrialRow(0), -1);
  Received r = core_->onEstimateTrial(estimateTrial(0));
  EXPECT_TRUE(r.trial_rows.empty());  // no row before both records are there
  EXPECT_EQ(db_->count("trial", 0, 0), 0);
  r = core_->onPlantTrial(plantTrial(0, 1.0));
  EXPECT_EQ(r.trial_rows, std::vector<std::int32_t>{0});
  const auto rows = db_->trial_rows(0);
  ASSERT_EQ(rows.size(), 1u);
  const recorder_db::TrialRow& row = rows[0];
  EXPECT_EQ(row.iteration, 0);
  EXPECT_EQ(row.attempt, 1u);
  EXPECT_EQ(row.start_ns, 1'000'000u);
  EXPECT_EQ(row.end_ns, 1'500'000u);
  EXPECT_EQ(row.samples, static_cast<std::uint32_t>(kN));
  EXPECT_NEAR(row.max_error_encoder, 0.3, 1e-12);
  EXPECT_NEAR(row.rms_error_encoder, std::sqrt(0.14 / 10.0), 1e-12);
  EXPECT_NEAR(row.max_error_estimate, 0.05, 1e-12);
  EXPECT_NEAR(row.rms_error_estimate, std::sqrt(0.0029 / 10.0), 1e-12);
  EXPECT_DOUBLE_EQ(row.ratio, 1.0);
  EXPECT_EQ(core_->highestTrialRow(0), 0);
}

// Seen but without a PlantTrial: 'incomplete' (e.g. the plant was killed mid-trial); no row.
TEST_F(RecorderCoreTest, AnAttemptWithoutItsPlantRecordIsIncomplete) {
  stored(core_->onTrialControl(control(4, ilc::TRIAL_RESET, 1), 1));
  EXPECT_EQ(db_->attempt_rows(0), (std::vector<AttemptRow>{{0, 4, 1, "incomplete", ""}}));
  stored(core_->onSensor(sensor(4, 0, 1.0, 2)));
  stored(core_->onEstimateTrial(estimateTrial(4, 2)));
  EXPECT_EQ(db_->attempt_rows(0),
            (std::vector<AttemptRow>{{0, 4, 1, "incomplete", ""}, {0, 4, 2, "incomplete", ""}}));
  EXPECT_EQ(db_->count("trial", 0, 4), 0);
  EXPECT_FALSE(core_->book(0)->used(4).has_value());
  EXPECT_FALSE(core_->hasCommandRecord(0, 4));
}

TEST_F(RecorderCoreTest, MalformedSamplesAreRejectedAndCounted) {
  rejected(core_->onSensor(sensor(0, kN + 1, 0.0)), "index", "11");
  EXPECT_EQ(core_->onSensor(sensor(0, 0, 0.0, 1, 3)).verdict, Verdict::kOtherPlant);
  ilc::PlantTrial too_long = plantTrial(0, 1.0);
  too_long.theta_m().resize(kN + 2);
  rejected(core_->onPlantTrial(too_long), "theta_m.size", "12");
  // A non-finite value: stored, it would take the place of the real sample (INSERT OR IGNORE).
  rejected(core_->onSensor(sensor(0, 1, kNaN)), "theta_m", "nan");
  EXPECT_EQ(core_->onSensor(sensor(0, 1, 0.5)).verdict, Verdict::kStored);
  EXPECT_EQ(core_->counts().rejected, 3u);
  EXPECT_EQ(core_->counts().other_plant, 1u);
  EXPECT_EQ(core_->counts().stored, 1u);
  EXPECT_EQ(db_->count("sensor", 3, 0), 0);
  EXPECT_EQ(db_->count("plant_trial", 0, 0), 0);
  EXPECT_EQ(db_->sensor_rows(0, 0, 1).at(0).theta_m, 0.5);
}

// Per attempt, a live index must be above the last; the last sample again is a repeat.
TEST_F(RecorderCoreTest, DuplicateAndOutOfOrderLiveSamplesAreRejected) {
  ASSERT_EQ(core_->onSensor(sensor(2, 5, 1.0)).verdict, Verdict::kStored);
  rejected(core_->onSensor(sensor(2, 5, 2.0)), "index", "5");  // other values
  // The same sample again (a lockstep plant publishes it again): stored once, not an error.
  EXPECT_EQ(core_->onSensor(sensor(2, 5, 1.0)).verdict, Verdict::kRepeat);
  EXPECT_EQ(core_->counts().repeats_live, 1u);
  rejected(core_->onSensor(sensor(2, 3, 2.0)), "index", "3");  // out of order
  // Index 3 of another attempt is its own stream.
  EXPECT_EQ(core_->onSensor(sensor(2, 3, 2.0, 2)).verdict, Verdict::kStored);
  ilc::ActuatorCommand c = command(2, 0, 0.5);
  c.u_fb(std::numeric_limits<double>::infinity());
  rejected(core_->onCommand(c), "u_fb", "inf");
  EXPECT_EQ(db_->sensor_rows(0, 2, 1),
            (std::vector<recorder_db::SensorRow>{{0, 2, 1, 5, 5005, 1.0, 1.5, 0.25}}));
  EXPECT_EQ(db_->count("command", 0, 2), 0);
  EXPECT_EQ(core_->counts().rejected, 3u);
}

// The controller's stale-timeout 0 V (sensor_stamp_ns 0) answers no sample: not stored, so
// the real command for that index still is.
TEST_F(RecorderCoreTest, AStaleTimeoutCommandIsNotStored) {
  ilc::ActuatorCommand stale = command(0, 4, 0.0);
  stale.sensor_stamp_ns(0);
  rejected(core_->onCommand(stale), "sensor_stamp_ns", "0");
  EXPECT_EQ(core_->onCommand(command(0, 4, 0.3)).verdict, Verdict::kStored);
  EXPECT_EQ(db_->command_rows(0, 0, 1).size(), 1u);
}

TEST_F(RecorderCoreTest, MalformedIlcInputsAreRejected) {
  ilc::IlcInput in = input(1, 0.5);
  in.u().resize(kN - 1);
  rejected(core_->onIlcInput(in), "u.size", "9");
  in = input(1, 0.5);
  in.u()[2] = kNaN;
  rejected(core_->onIlcInput(in), "u[2]", "nan");
  in = input(1, 0.5);
  in.u()[6] = 11.0;
  const Received big = core_->onIlcInput(in);
  rejected(big, "u[6]", "11");
  EXPECT_NE(big.rejection.why.find("u_max"), std::string::npos) << big.rejection.why;
  in = input(1, 0.5);
  in.sample_time(0.2);
  rejected(core_->onIlcInput(in), "sample_time", "0.20000000000000001");
  EXPECT_EQ(db_->count("ilc_input", 0, 1), 0);
  // The real input is not shadowed by any of them; the same again is a replay, and another
  // input claiming the iteration changes nothing (the learner publishes one per iteration).
  EXPECT_EQ(core_->onIlcInput(input(1, 0.25)).verdict, Verdict::kStored);
  EXPECT_EQ(core_->onIlcInput(input(1, 0.25)).verdict, Verdict::kAlreadyStored);
  EXPECT_EQ(core_->onIlcInput(input(1, -0.5)).verdict, Verdict::kAlreadyStored);
  EXPECT_EQ(db_->count("ilc_input", 0, 1), kN);
  EXPECT_EQ(db_->ilc_input_rows(0, 1).at(3).u, 0.25);
}

TEST_F(RecorderCoreTest, MalformedTrialRecordsAreRejectedAndTheRealOneGivesTheRow) {
  ilc::PlantTrial short_completed = plantTrial(0, 1.0);
  short_completed.theta_a_encoder().resize(kN - 3);
  rejected(core_->onPlantTrial(short_completed), "theta_a_encoder.size", "7");
  ilc::PlantTrial nan_record = plantTrial(0, 1.0);
  nan_record.arm_acc()[7] = kNaN;
  rejected(core_->onPlantTrial(nan_record), "arm_acc[7]", "nan");
  ilc::PlantTrial unknown = plantTrial(0, 1.0);
  unknown.outcome(static_cast<ilc::TrialOutcome>(9));
  rejected(core_->onPlantTrial(unknown), "outcome", "9");
  ilc::EstimateTrial bad_missing = estimateTrial(0);
  bad_missing.missing({6, 4});
  rejected(core_->onEstimateTrial(bad_missing), "missing[1]", "4");
  ilc::EstimateTrial nan_estimate = estimateTrial(0);
  nan_estimate.theta_a_hat()[4] = kNaN;
  rejected(core_->onEstimateTrial(nan_estimate), "theta_a_hat[4]", "nan");
  ilc::CommandTrial c = commandTrial(0);
  c.u_fb().pop_back();
  rejected(core_->onCommandTrial(c), "u_fb.size", "9");
  c = commandTrial(0);
  c.sensor_stamp_ns()[4] = c.sensor_stamp_ns()[3];
  rejected(core_->onCommandTrial(c), "sensor_stamp_ns[4]", "5003");
  EXPECT_EQ(db_->count("plant_trial", 0, 0), 0);
  EXPECT_EQ(db_->count("command", 0, 0), 0);
  EXPECT_TRUE(db_->attempt_rows(0).empty());

  stored(core_->onPlantTrial(plantTrial(0, 1.0)));
  EXPECT_EQ(core_->onEstimateTrial(estimateTrial(0)).trial_rows, std::vector<std::int32_t>{0});
  stored(core_->onCommandTrial(commandTrial(0)));
  // A record of the attempt again (another delivery, other numbers) is already stored: the
  // first record of an attempt stays, and so does the row.
  EXPECT_EQ(core_->onPlantTrial(plantTrial(0, 0.5)).verdict, Verdict::kAlreadyStored);
  EXPECT_EQ(core_->onCommandTrial(commandTrial(0)).verdict, Verdict::kAlreadyStored);
  const auto rows = db_->trial_rows(0);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_NEAR(rows[0].max_error_encoder, 0.3, 1e-12);
  EXPECT_NEAR(rows[0].max_error_estimate, 0.05, 1e-12);
  EXPECT_EQ(core_->counts().rejected, 7u);
}

TEST_F(RecorderCoreTest, MalformedControlStateAndStatusAreRejected) {
  ilc::TrialControl unknown = control(0, ilc::TRIAL_RESET);
  unknown.command(static_cast<ilc::TrialCommandKind>(42));
  rejected(core_->onTrialControl(unknown, 1), "command", "42");
  ilc::TrialControl wrong_n = control(0, ilc::TRIAL_RESET);
  wrong_n.samples(kN + 1);
  rejected(core_->onTrialControl(wrong_n, 2), "samples", "11");
  ilc::TrialState st = state(1, 1, static_cast<ilc::TrialPhase>(17));
  rejected(core_->onTrialState(st, 6), "phase", "17");
  st.phase(ilc::PHASE_READY);
  st.index(kN + 5);
  rejected(core_->onTrialState(st, 7), "index", "15");
  ilc::ServiceStatus status;
  status.role(static_cast<ilc::ServiceRole>(99));
  rejected(core_->onStatus(status), "role", "99");
  status.role(ilc::ROLE_PLANT);
  status.ready_trial(-9);
  rejected(core_->onStatus(status), "ready_trial", "-9");
  EXPECT_EQ(core_->counts().rejected, 6u);
  EXPECT_TRUE(db_->control_rows().empty());
  EXPECT_TRUE(db_->trial_state_rows().empty());
  EXPECT_TRUE(db_->status_rows().empty());
}

// Controls, states and statuses are stored once per message: the same one again (replayed
// history after a restart) is already stored, and keeps the first receipt time. An earlier
// trial's control (no longer "stale": history) is stored like any other.
TEST_F(RecorderCoreTest, ControlsStatesAndStatusesAreStoredOnce) {
  EXPECT_EQ(core_->onTrialControl(control(2, ilc::TRIAL_START), 10).verdict, Verdict::kStored);
  EXPECT_EQ(core_->onTrialControl(control(2, ilc::TRIAL_START), 11).verdict,
            Verdict::kAlreadyStored);
  EXPECT_EQ(core_->onTrialControl(control(1, ilc::TRIAL_START), 12).verdict, Verdict::kStored);
  ilc::TrialControl done = control(kK, ilc::EXPERIMENT_DONE, 0);
  EXPECT_EQ(core_->onTrialControl(done, 13).verdict, Verdict::kStored);
  const ilc::TrialState st = state(2, 1, ilc::PHASE_RUNNING, 4);
  EXPECT_EQ(core_->onTrialState(st, 14).verdict, Verdict::kStored);
  EXPECT_EQ(core_->onTrialState(st, 15).verdict, Verdict::kAlreadyStored);
  ilc::ServiceStatus status;
  status.role(ilc::ROLE_CONTROLLER);
  status.stamp_ns(123);
  EXPECT_EQ(core_->onStatus(status).verdict, Verdict::kStored);
  EXPECT_EQ(core_->onStatus(status).verdict, Verdict::kAlreadyStored);
  EXPECT_EQ(core_->counts().already_stored, 3u);
  EXPECT_EQ(core_->counts().rejected, 0u);
  EXPECT_EQ(db_->control_rows(), (std::vector<recorder_db::ControlRow>{
                                     {10, 0, 2, 1, "start", kN, "learning", 2},
                                     {12, 0, 1, 1, "start", kN, "learning", 1},
                                     {13, 0, kK, 0, "experiment_done", kN, "learning", kK}}));
  EXPECT_EQ(db_->trial_state_rows().size(), 1u);
  EXPECT_EQ(db_->status_rows().size(), 1u);
  // EXPERIMENT_DONE names no attempt: trials 1 and 2 are known, trial K is not.
  EXPECT_EQ(db_->attempt_rows(0),
            (std::vector<AttemptRow>{{0, 1, 1, "incomplete", ""}, {0, 2, 1, "incomplete", ""}}));
}

// A command record whose stamps contradict a sample of its attempt received live (a forged or
// garbled record, e.g. a stranger's with stamps 1 .. N) answers no sample of it: rejected, it
// fills nothing, and the controller's own record later fills the gaps.
TEST_F(RecorderCoreTest, CommandRecordContradictingALiveSampleFillsNothing) {
  stored(core_->onSensor(sensor(1, 0, 0.1)));
  stored(core_->onSensor(sensor(1, 1, 0.2)));
  ilc::CommandTrial forged = commandTrial(1);
  for (int t = 0; t < kN; ++t) forged.sensor_stamp_ns()[t] = static_cast<std::uint64_t>(t) + 1;
  rejected(core_->onCommandTrial(forged), "sensor_stamp_ns[0]", "1");
  EXPECT_EQ(db_->count("command", 0, 1, 1), 0);
  EXPECT_FALSE(core_->hasCommandRecord(0, 1));
  stored(core_->onCommandTrial(commandTrial(1)));
  EXPECT_EQ(db_->count("command", 0, 1, 1), kN);
}

// The command record fills the command rows of its attempt that the live stream missed; a
// live row stays as it arrived, a sample no command answered stays empty.
TEST_F(RecorderCoreTest, CommandRecordFillsTheGapsOfItsAttempt) {
  ilc::ActuatorCommand live = command(1, 3, 9.0);
  live.sensor_stamp_ns(5003);
  ASSERT_EQ(core_->onCommand(live).verdict, Verdict::kStored);
  ASSERT_EQ(core_->onPlantTrial(plantTrial(1, 1.0)).verdict, Verdict::kStored);
  stored(core_->onEstimateTrial(estimateTrial(1)));
  EXPECT_FALSE(core_->hasCommandRecord(0, 1));
  const Received r = core_->onCommandTrial(commandTrial(1, 1, {5}));
  EXPECT_EQ(r.verdict, Verdict::kStored) << text(r);
  EXPECT_TRUE(core_->hasCommandRecord(0, 1));
  EXPECT_EQ(db_->command_trial_rows(0),
            (std::vector<recorder_db::CommandTrialRow>{{0, 1, 1, kN, kN - 1}}));
  const auto rows = db_->command_rows(0, 1, 1);
  ASSERT_EQ(rows.size(), static_cast<std::size_t>(kN - 1));  // all but index 5
  for (const recorder_db::CommandRow& row : rows) {
    SCOPED_TRACE("index " + std::to_string(row.idx));
    EXPECT_NE(row.idx, 5u);
    if (row.idx == 3) {
      EXPECT_EQ(row, (recorder_db::CommandRow{0, 1, 1, 3, 5003, 9.0, 0.0, 9.0}));
    } else {
      EXPECT_EQ(row.sensor_stamp_ns, 5000u + row.idx);
      EXPECT_EQ(row.u, 0.5 * row.idx);
    }
  }
  // Another attempt's record fills its own attempt only.
  stored(core_->onCommandTrial(commandTrial(1, 2)));
  EXPECT_EQ(db_->count("command", 0, 1, 1), kN - 1);
  EXPECT_EQ(db_->count("command", 0, 1, 2), kN);
  EXPECT_TRUE(core_->hasCommandRecord(0, 1)) << "of the used attempt, 1";
  // 8 of attempt 1's 9 rows and attempt 2's 10 came from records; the sensor rows from the
  // PlantTrial, the estimates from the EstimateTrial.
  const RecorderCore::FilledRows filled = core_->filledRows(0);
  EXPECT_EQ(filled.command, 18u);
  EXPECT_EQ(filled.sensor, static_cast<std::uint64_t>(kN + 1));
  EXPECT_EQ(filled.estimate, static_cast<std::uint64_t>(kN + 1));
}

}  // namespace
}  // namespace flexarm::recorder
