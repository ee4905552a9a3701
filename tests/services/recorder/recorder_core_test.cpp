// RecorderCore without DDS: rows in a temporary database, validation, back-fill, trial rows.
#include "recorder/recorder_core.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>
#include <unistd.h>
#include <vector>

#include "reference/s_curve.hpp"

namespace flexarm::recorder {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// N = 1.0 / 0.1 = 10 samples; S-curve to 1 rad, at rest for 0.2 s, 0.4 s of +a and -a.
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

Eigen::VectorXd reference() { return sampleSCurve(smallConfig().reference, 0.1).angle; }

// y(t) = r(t) - e(t): the trial's error is e by construction (t = 0 excluded from metrics).
std::vector<double> withError(const std::vector<double>& e) {
  const Eigen::VectorXd r = reference();
  std::vector<double> y(kN + 1);
  for (int t = 0; t <= kN; ++t) y[t] = r(t) - e[t];
  return y;
}

// Error of the arm encoder: a large e(0) that must not count, then 0.1, -0.3, 0.2 at t = 1..3.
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

ilc::PlantTrial plantTrial(std::uint32_t plant, std::int32_t trial, double scale) {
  ilc::PlantTrial t;
  t.plant_id(plant);
  t.trial(trial);
  t.outcome(ilc::TRIAL_COMPLETED);
  t.start_ns(1'000'000 + 10 * static_cast<std::uint64_t>(trial));
  t.end_ns(2'000'000 + 10 * static_cast<std::uint64_t>(trial));
  t.missed_commands(0);
  std::vector<double> theta_m(kN + 1), acc(kN + 1), u(kN);
  for (int i = 0; i <= kN; ++i) {
    theta_m[i] = 0.01 * i;
    acc[i] = -0.5 * i;
  }
  for (int i = 0; i < kN; ++i) u[i] = 0.1 * i;
  t.theta_m(theta_m);
  t.arm_acc(acc);
  t.theta_a_encoder(withError(encoderError(scale)));
  t.u(u);
  return t;
}

ilc::EstimateTrial estimateTrial(std::uint32_t plant, std::int32_t trial) {
  ilc::EstimateTrial e;
  e.plant_id(plant);
  e.trial(trial);
  e.estimator("accelerometer");
  e.theta_a_hat(withError(estimateError()));
  e.missing({4, 6});
  return e;
}

ilc::SensorSample sensor(std::uint32_t plant, std::int32_t trial, std::uint32_t index,
                         double theta_m) {
  ilc::SensorSample s;
  s.plant_id(plant);
  s.trial(trial);
  s.index(index);
  s.stamp_ns(5000 + index);
  s.theta_m(theta_m);
  s.arm_acc(1.5);
  s.theta_a_encoder(0.25);
  return s;
}

// The controller's record of trial `trial` as plantTrial() spans it: the command for sample t
// answers a sample stamped 1'000'100 + 10 trial + 100 t, with u = 0.5 t; `skipped` got none.
ilc::CommandTrial commandTrial(std::uint32_t plant, std::int32_t trial,
                               std::vector<std::uint32_t> skipped = {},
                               std::uint64_t offset = 0) {
  ilc::CommandTrial c;
  c.plant_id(plant);
  c.trial(trial);
  std::vector<std::uint64_t> stamp(kN);
  std::vector<double> u_fb(kN), u_ilc(kN), u(kN);
  for (int t = 0; t < kN; ++t) {
    stamp[t] = 1'000'100 + 10 * static_cast<std::uint64_t>(trial) + 100 * t + offset;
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

ilc::TrialControl control(std::int32_t trial, ilc::TrialCommandKind kind) {
  ilc::TrialControl c;
  c.plant_id(0);
  c.trial(trial);
  c.command(kind);
  c.samples(kN);
  return c;
}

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
    for (const char* suffix : {"", "-wal", "-shm"}) {
      std::filesystem::remove(path_.string() + suffix);
    }
  }

  std::filesystem::path path_;
  std::unique_ptr<recorder_db::RunDatabase> db_;
  std::unique_ptr<RecorderCore> core_;
};

TEST_F(RecorderCoreTest, SamplesOfEveryTopicLandInTheDatabase) {
  EXPECT_EQ(core_->onSensor(sensor(0, 2, 3, 0.75)).verdict, Verdict::kStored);
  ilc::ActuatorCommand c;
  c.plant_id(0);
  c.trial(2);
  c.index(3);
  c.sensor_stamp_ns(5003);
  c.u_fb(1.0);
  c.u_ilc(-0.5);
  c.u(0.5);
  EXPECT_EQ(core_->onCommand(c).verdict, Verdict::kStored);
  ilc::ArmAngleEstimate a;
  a.plant_id(0);
  a.trial(2);
  a.index(3);
  a.theta_a_hat(0.125);
  EXPECT_EQ(core_->onArmEstimate(a).verdict, Verdict::kStored);
  ilc::IlcInput in;
  in.plant_id(0);
  in.iteration(2);
  in.sample_time(0.1);
  in.u(std::vector<double>(kN, 0.5));
  EXPECT_EQ(core_->onIlcInput(in).verdict, Verdict::kStored);
  EXPECT_EQ(core_->onTrialControl(control(2, ilc::TRIAL_RESET), 77).verdict, Verdict::kStored);
  ilc::TrialState st;
  st.plant_id(0);
  st.trial(2);
  st.phase(ilc::PHASE_READY);
  st.index(0);
  EXPECT_EQ(core_->onTrialState(st, 78).verdict, Verdict::kStored);
  ilc::ServiceStatus status;
  status.role(ilc::ROLE_LEARNER);
  status.plant_id(4);  // status rows are kept for every plant
  status.stamp_ns(99);
  status.ready_trial(3);
  status.last_error("none");
  EXPECT_EQ(core_->onStatus(status).verdict, Verdict::kStored);
  EXPECT_EQ(core_->onEstimateTrial(estimateTrial(0, 2)).verdict, Verdict::kStored);
  core_->writeMeta({"/tmp/x.yaml", "sample_time: 0.1\n", 42, "2026-01-01T00:00:00Z", 17});
  db_->flush();

  // Read back through a second connection: the rows are committed to the file.
  recorder_db::RunDatabase reader(path_.string());
  EXPECT_EQ(reader.sensor_rows(0, 2),
            (std::vector<recorder_db::SensorRow>{{0, 2, 3, 5003, 0.75, 1.5, 0.25}}));
  EXPECT_EQ(reader.command_rows(0, 2),
            (std::vector<recorder_db::CommandRow>{{0, 2, 3, 5003, 1.0, -0.5, 0.5}}));
  // The live estimate, with the other indices filled from the EstimateTrial.
  const auto estimates = reader.estimate_rows(0, 2);
  ASSERT_EQ(estimates.size(), static_cast<std::size_t>(kN + 1));
  EXPECT_EQ(estimates[3], (recorder_db::EstimateRow{0, 2, 3, 0.125}));
  EXPECT_EQ(reader.count("ilc_input", 0, 2), kN);
  EXPECT_EQ(reader.control_rows(),
            (std::vector<recorder_db::ControlRow>{{77, 0, 2, "reset", kN}}));
  EXPECT_EQ(reader.trial_state_rows(),
            (std::vector<recorder_db::TrialStateRow>{{78, 0, 2, "ready", 0}}));
  ASSERT_EQ(reader.status_rows().size(), 1u);
  EXPECT_EQ(reader.status_rows()[0].role, "learner");
  EXPECT_EQ(reader.status_rows()[0].plant_id, 4u);
  EXPECT_EQ(reader.estimate_trial_rows(0),
            (std::vector<recorder_db::EstimateTrialRow>{{0, 2, "accelerometer", kN + 1, 2, "4,6"}}));
  EXPECT_EQ(reader.count("trial_estimate", 0, 2), kN + 1);
  EXPECT_EQ(reader.meta("config_path"), std::optional<std::string>("/tmp/x.yaml"));
  EXPECT_EQ(reader.meta("config"), std::optional<std::string>("sample_time: 0.1\n"));
  EXPECT_EQ(reader.meta("seed"), std::optional<std::string>("42"));
  EXPECT_EQ(reader.meta("started_at"), std::optional<std::string>("2026-01-01T00:00:00Z"));
  EXPECT_EQ(reader.meta("domain"), std::optional<std::string>("17"));
  EXPECT_EQ(reader.meta("samples"), std::optional<std::string>("10"));
  EXPECT_EQ(core_->counts().stored, 8u);
  EXPECT_EQ(core_->counts().rejected, 0u);
}

// The identification trial (kIdentificationTrial = -1) is stored like any trial with its own
// sample count, N_id = identification.duration / T = 100 s / 0.1 s = 1000 here, and gets no
// trial row; samples beyond N_id, and trial -1 when the duration is unusable, are refused.
TEST_F(RecorderCoreTest, StoresTheIdentificationTrialWithItsOwnSampleCount) {
  constexpr int kNid = 1000;
  EXPECT_EQ(core_->identificationSamples(), kNid);
  ilc::TrialControl reset = control(kIdentificationTrial, ilc::TRIAL_RESET);
  reset.samples(kNid);
  EXPECT_EQ(core_->onTrialControl(reset, 1).verdict, Verdict::kStored);
  ilc::TrialControl start = reset;
  start.command(ilc::TRIAL_START);
  EXPECT_EQ(core_->onTrialControl(start, 2).verdict, Verdict::kStored);
  EXPECT_EQ(core_->onSensor(sensor(0, kIdentificationTrial, 0, 0.0)).verdict, Verdict::kStored);
  EXPECT_EQ(core_->onSensor(sensor(0, kIdentificationTrial, 900, 1.5)).verdict, Verdict::kStored);
  Received r = core_->onSensor(sensor(0, kIdentificationTrial, kNid + 1, 0.0));
  EXPECT_EQ(r.verdict, Verdict::kRejected);
  EXPECT_EQ(r.field, "index");
  ilc::ActuatorCommand c;
  c.plant_id(0);
  c.trial(kIdentificationTrial);
  c.index(900);
  c.sensor_stamp_ns(9000);
  c.u_ilc(1.0);
  c.u_fb(-0.25);
  c.u(0.75);
  EXPECT_EQ(core_->onCommand(c).verdict, Verdict::kStored);
  ilc::PlantTrial record = plantTrial(0, 0, 1.0);
  record.trial(kIdentificationTrial);
  record.theta_m(std::vector<double>(kNid + 1, 0.5));
  record.arm_acc(std::vector<double>(kNid + 1, 0.0));
  record.theta_a_encoder(std::vector<double>(kNid + 1, 0.1));
  record.u(std::vector<double>(kNid, 0.75));
  r = core_->onPlantTrial(record);
  EXPECT_EQ(r.verdict, Verdict::kStored) << r.field << " = " << r.value << ": " << r.why;
  EXPECT_TRUE(r.trial_rows.empty());
  ilc::TrialState state;
  state.plant_id(0);
  state.trial(kIdentificationTrial);
  state.phase(ilc::PHASE_COMPLETED);
  state.index(kNid);
  EXPECT_EQ(core_->onTrialState(state, 3).verdict, Verdict::kStored);
  db_->flush();
  EXPECT_EQ(db_->count("plant_trial", 0, kIdentificationTrial), 1);
  EXPECT_EQ(db_->count("applied_input", 0, kIdentificationTrial), kNid);
  EXPECT_EQ(db_->count("sensor", 0, kIdentificationTrial), kNid + 1);  // live + back-filled
  EXPECT_EQ(db_->sensor_rows(0, kIdentificationTrial)[900].theta_m, 1.5);  // the live row
  EXPECT_EQ(db_->command_rows(0, kIdentificationTrial).at(0).u_ilc, 1.0);
  EXPECT_EQ(db_->count("trial", 0, kIdentificationTrial), 0);
  // The learning trials that follow are unaffected: trial 0 is the next one.
  EXPECT_EQ(core_->onTrialControl(control(0, ilc::TRIAL_RESET), 4).verdict, Verdict::kStored);

  ExperimentConfig unusable = smallConfig();
  unusable.identification.duration = 1.05;  // not a multiple of 0.1 s
  RecorderCore other(*db_, unusable, {0});
  EXPECT_EQ(other.identificationSamples(), 0);
  r = other.onSensor(sensor(0, kIdentificationTrial, 0, 0.0));
  EXPECT_EQ(r.verdict, Verdict::kRejected);
  EXPECT_EQ(r.field, "trial");
}

TEST_F(RecorderCoreTest, MalformedSamplesAreRejectedAndCounted) {
  Received r = core_->onSensor(sensor(0, 0, kN + 1, 0.0));
  EXPECT_EQ(r.verdict, Verdict::kRejected);
  EXPECT_EQ(r.field, "index");
  EXPECT_EQ(r.value, "11");
  r = core_->onSensor(sensor(0, -2, 0, 0.0));  // -1 is the identification trial; -2 is none
  EXPECT_EQ(r.verdict, Verdict::kRejected);
  EXPECT_EQ(r.field, "trial");
  EXPECT_EQ(r.value, "-2");
  r = core_->onSensor(sensor(3, 0, 0, 0.0));
  EXPECT_EQ(r.verdict, Verdict::kOtherPlant);
  ilc::PlantTrial too_long = plantTrial(0, 0, 1.0);
  too_long.theta_m().resize(kN + 2);
  r = core_->onPlantTrial(too_long);
  EXPECT_EQ(r.verdict, Verdict::kRejected);
  EXPECT_EQ(r.field, "theta_m.size");
  EXPECT_EQ(core_->counts().rejected, 3u);
  EXPECT_EQ(core_->counts().other_plant, 1u);
  EXPECT_EQ(core_->counts().stored, 0u);
  EXPECT_EQ(db_->count("sensor", 0, 0), 0);
  EXPECT_EQ(db_->count("sensor", 3, 0), 0);
  EXPECT_EQ(db_->count("plant_trial", 0, 0), 0);
}

// A non-finite value is malformed: stored, it would take the place of the real sample (live
// rows are INSERT OR IGNORE) and the back-fill could not repair it.
TEST_F(RecorderCoreTest, NonFiniteValuesAreRejectedNamingTheField) {
  const Received r = core_->onSensor(sensor(0, 0, 1, kNaN));
  EXPECT_EQ(r.verdict, Verdict::kRejected);
  EXPECT_EQ(r.field, "theta_m");
  EXPECT_EQ(r.value, "nan");
  EXPECT_EQ(db_->count("sensor", 0, 0), 0);
  EXPECT_EQ(core_->onSensor(sensor(0, 0, 1, 0.5)).verdict, Verdict::kStored);
  const auto rows = db_->sensor_rows(0, 0);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].theta_m, 0.5);
}

TEST_F(RecorderCoreTest, BackFillFillsGapsWithoutDuplicatingLiveRows) {
  for (std::uint32_t t : {0u, 2u, 5u}) core_->onSensor(sensor(0, 1, t, 100.0 + t));
  ASSERT_EQ(core_->onPlantTrial(plantTrial(0, 1, 1.0)).verdict, Verdict::kStored);
  core_->onPlantTrial(plantTrial(0, 1, 1.0));  // delivered twice
  const auto rows = db_->sensor_rows(0, 1);
  ASSERT_EQ(rows.size(), static_cast<std::size_t>(kN + 1));
  EXPECT_EQ(db_->count("sensor", 0, 1), kN + 1);
  const std::vector<double> enc = withError(encoderError(1.0));
  for (std::uint32_t t = 0; t <= kN; ++t) {
    SCOPED_TRACE(t);
    EXPECT_EQ(rows[t].idx, t);
    if (t == 0 || t == 2 || t == 5) {  // live row kept: its stamp and values
      EXPECT_EQ(rows[t].stamp_ns, 5000u + t);
      EXPECT_EQ(rows[t].theta_m, 100.0 + t);
    } else {  // back-filled from the record: stamp 0
      EXPECT_EQ(rows[t].stamp_ns, 0u);
      EXPECT_EQ(rows[t].theta_m, 0.01 * t);
      EXPECT_EQ(rows[t].arm_acc, -0.5 * t);
      EXPECT_EQ(rows[t].theta_a_encoder, enc[t]);
    }
  }
  EXPECT_EQ(db_->count("applied_input", 0, 1), kN);

  // The whole-record estimate fills the live estimate table's gaps the same way.
  ilc::ArmAngleEstimate live;
  live.plant_id(0);
  live.trial(1);
  live.index(4);
  live.theta_a_hat(-7.0);
  core_->onArmEstimate(live);
  core_->onEstimateTrial(estimateTrial(0, 1));
  const auto estimates = db_->estimate_rows(0, 1);
  ASSERT_EQ(estimates.size(), static_cast<std::size_t>(kN + 1));
  const std::vector<double> hat = withError(estimateError());
  for (std::uint32_t t = 0; t <= kN; ++t) {
    EXPECT_EQ(estimates[t].theta_a_hat, t == 4 ? -7.0 : hat[t]) << t;
  }
  EXPECT_EQ(db_->count("trial_estimate", 0, 1), kN + 1);

  const auto summary = db_->plant_trial_rows(0);
  ASSERT_EQ(summary.size(), 1u);
  EXPECT_EQ(summary[0].outcome, "completed");
  EXPECT_EQ(summary[0].samples, static_cast<std::uint32_t>(kN + 1));
}

// Hand computation, e(t) for t = 1 .. N = 10 (t = 0 excluded):
//   encoder  e = 0.1, -0.3, 0.2, 0 ...: max 0.3, rms sqrt((0.01 + 0.09 + 0.04) / 10)
//   estimate e = 0, 0, 0.05, 0, 0, 0, -0.02, 0 ...: max 0.05, rms sqrt((0.0025 + 0.0004) / 10)
// Tolerance 1e-12: y = r - e and e = r - y lose at most a few ulps of r (|r| <= 1).
TEST_F(RecorderCoreTest, TrialRowMetricsMatchHandComputation) {
  EXPECT_EQ(core_->highestTrialRow(0), -1);
  Received r = core_->onEstimateTrial(estimateTrial(0, 0));
  EXPECT_TRUE(r.trial_rows.empty());  // no row before both records are there
  EXPECT_EQ(db_->count("trial", 0, 0), 0);
  r = core_->onPlantTrial(plantTrial(0, 0, 1.0));
  EXPECT_EQ(r.trial_rows, std::vector<std::int32_t>{0});
  const auto rows = db_->trial_rows(0);
  ASSERT_EQ(rows.size(), 1u);
  const recorder_db::TrialRow& row = rows[0];
  EXPECT_EQ(row.iteration, 0);
  EXPECT_EQ(row.start_ns, 1'000'000u);
  EXPECT_EQ(row.end_ns, 2'000'000u);
  EXPECT_EQ(row.samples, static_cast<std::uint32_t>(kN));
  EXPECT_NEAR(row.max_error_encoder, 0.3, 1e-12);
  EXPECT_NEAR(row.rms_error_encoder, std::sqrt(0.14 / 10.0), 1e-12);
  EXPECT_NEAR(row.max_error_estimate, 0.05, 1e-12);
  EXPECT_NEAR(row.rms_error_estimate, std::sqrt(0.0029 / 10.0), 1e-12);
  EXPECT_DOUBLE_EQ(row.ratio, 1.0);
  EXPECT_EQ(core_->highestTrialRow(0), 0);
}

TEST_F(RecorderCoreTest, AbortedTrialGetsNoTrialRow) {
  ilc::PlantTrial aborted = plantTrial(0, 0, 1.0);
  aborted.outcome(ilc::TRIAL_ABORTED);
  aborted.reason("command timeout");
  core_->onPlantTrial(aborted);
  const Received r = core_->onEstimateTrial(estimateTrial(0, 0));
  EXPECT_TRUE(r.trial_rows.empty());
  EXPECT_EQ(db_->count("trial", 0, 0), 0);
  ASSERT_EQ(db_->plant_trial_rows(0).size(), 1u);
  EXPECT_EQ(db_->plant_trial_rows(0)[0].outcome, "aborted");
  EXPECT_EQ(db_->plant_trial_rows(0)[0].reason, "command timeout");
}

// Trial 1's errors are trial 0's scaled by 0.25, so its ratio is 0.075 / 0.3 = 0.25.
TEST_F(RecorderCoreTest, RatioIsUpdatedWhenTrialZeroArrivesLate) {
  core_->onPlantTrial(plantTrial(0, 1, 0.25));
  Received r = core_->onEstimateTrial(estimateTrial(0, 1));
  EXPECT_EQ(r.trial_rows, std::vector<std::int32_t>{1});
  auto rows = db_->trial_rows(0);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_TRUE(std::isnan(rows[0].ratio));  // NULL until trial 0 is known
  EXPECT_EQ(core_->highestTrialRow(0), 1);

  core_->onEstimateTrial(estimateTrial(0, 0));
  r = core_->onPlantTrial(plantTrial(0, 0, 1.0));
  EXPECT_EQ(r.trial_rows, (std::vector<std::int32_t>{0, 1}));
  rows = db_->trial_rows(0);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_DOUBLE_EQ(rows[0].ratio, 1.0);
  EXPECT_NEAR(rows[1].ratio, 0.25, 1e-12);
  EXPECT_NEAR(rows[1].max_error_encoder, 0.075, 1e-12);
  EXPECT_EQ(core_->highestTrialRow(0), 1);
}

TEST_F(RecorderCoreTest, StartOfARepeatedTrialDeletesTheEarlierAttempt) {
  // The first START of a trial deletes nothing.
  EXPECT_TRUE(core_->onTrialControl(control(0, ilc::TRIAL_START), 1).note.empty());
  core_->onSensor(sensor(0, 0, 0, 9.0));
  core_->onPlantTrial(plantTrial(0, 0, 1.0));
  core_->onEstimateTrial(estimateTrial(0, 0));
  ASSERT_EQ(db_->count("trial", 0, 0), 1);
  const Received r = core_->onTrialControl(control(0, ilc::TRIAL_START), 2);
  EXPECT_FALSE(r.note.empty());
  EXPECT_EQ(db_->count("sensor", 0, 0), 0);
  EXPECT_EQ(db_->count("trial", 0, 0), 0);
  EXPECT_EQ(db_->count("trial_estimate", 0, 0), 0);
  EXPECT_EQ(db_->count("applied_input", 0, 0), 0);
  EXPECT_EQ(core_->highestTrialRow(0), -1);
  EXPECT_EQ(core_->counts().repeats, 1u);
  // The new attempt's live sample is stored, not ignored as a duplicate.
  core_->onSensor(sensor(0, 0, 0, 3.0));
  const auto rows = db_->sensor_rows(0, 0);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].theta_m, 3.0);
}

// The first START of a trial can arrive after the attempt's own records (another topic, and a
// lockstep trial lasts tens of milliseconds): it is not a repeat and deletes nothing.
TEST_F(RecorderCoreTest, ALateFirstStartKeepsTheTrialsData) {
  core_->onTrialControl(control(0, ilc::TRIAL_RESET), 1);
  core_->onSensor(sensor(0, 0, 0, 9.0));
  core_->onPlantTrial(plantTrial(0, 0, 1.0));
  core_->onEstimateTrial(estimateTrial(0, 0));
  ASSERT_EQ(db_->count("trial", 0, 0), 1);
  const Received r = core_->onTrialControl(control(0, ilc::TRIAL_START), 2);
  EXPECT_TRUE(r.note.empty()) << r.note;
  EXPECT_EQ(db_->count("trial", 0, 0), 1);
  EXPECT_EQ(db_->count("sensor", 0, 0), kN + 1);
  EXPECT_EQ(core_->counts().repeats, 0u);
  // A second START of trial 0 is a repeat.
  EXPECT_FALSE(core_->onTrialControl(control(0, ilc::TRIAL_START), 3).note.empty());
  EXPECT_EQ(db_->count("trial", 0, 0), 0);
}

// An estimate that is not finite is malformed: rejected naming the index, no trial row; the
// real EstimateTrial that follows gives the row.
TEST_F(RecorderCoreTest, NonFiniteEstimateIsRejectedAndTheRealOneGivesTheRow) {
  ilc::EstimateTrial e = estimateTrial(0, 0);
  e.theta_a_hat()[4] = kNaN;
  core_->onPlantTrial(plantTrial(0, 0, 1.0));
  Received r = core_->onEstimateTrial(e);
  EXPECT_EQ(r.verdict, Verdict::kRejected);
  EXPECT_EQ(r.field, "theta_a_hat[4]");
  EXPECT_EQ(r.value, "nan");
  EXPECT_TRUE(r.trial_rows.empty());
  EXPECT_EQ(db_->count("trial", 0, 0), 0);
  r = core_->onEstimateTrial(estimateTrial(0, 0));
  EXPECT_EQ(r.trial_rows, std::vector<std::int32_t>{0});
  const auto rows = db_->trial_rows(0);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_NEAR(rows[0].max_error_encoder, 0.3, 1e-12);
  EXPECT_NEAR(rows[0].max_error_estimate, 0.05, 1e-12);
}

// Every rejection of a live sample names the field and the value, and stores nothing.
TEST_F(RecorderCoreTest, DuplicateOutOfOrderAndFutureLiveSamplesAreRejected) {
  ASSERT_EQ(core_->onTrialControl(control(2, ilc::TRIAL_START), 1).verdict, Verdict::kStored);
  ASSERT_EQ(core_->onSensor(sensor(0, 2, 5, 1.0)).verdict, Verdict::kStored);
  Received r = core_->onSensor(sensor(0, 2, 5, 2.0));  // duplicate: index 5, other values
  EXPECT_EQ(r.verdict, Verdict::kRejected);
  EXPECT_EQ(r.field, "index");
  EXPECT_EQ(r.value, "5");
  // The same sample again (a lockstep plant publishes it again): stored once, not an error.
  EXPECT_EQ(core_->onSensor(sensor(0, 2, 5, 1.0)).verdict, Verdict::kRepeat);
  EXPECT_EQ(core_->counts().repeats_live, 1u);
  r = core_->onSensor(sensor(0, 2, 3, 2.0));  // out of order
  EXPECT_EQ(r.verdict, Verdict::kRejected);
  EXPECT_EQ(r.field, "index");
  r = core_->onSensor(sensor(0, 1002, 0, 2.0));  // no such trial started
  EXPECT_EQ(r.verdict, Verdict::kRejected);
  EXPECT_EQ(r.field, "trial");
  EXPECT_EQ(r.value, "1002");
  EXPECT_EQ(core_->onSensor(sensor(0, 3, 0, 2.0)).verdict, Verdict::kStored) << "the next trial";
  ilc::ActuatorCommand c;
  c.plant_id(0);
  c.trial(2);
  c.index(0);
  c.sensor_stamp_ns(77);
  c.u(0.5);
  c.u_fb(std::numeric_limits<double>::infinity());
  c.u_ilc(0.0);
  r = core_->onCommand(c);
  EXPECT_EQ(r.verdict, Verdict::kRejected);
  EXPECT_EQ(r.field, "u_fb");
  EXPECT_EQ(r.value, "inf");
  const auto rows = db_->sensor_rows(0, 2);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].theta_m, 1.0) << "the first sample kept, not the duplicate";
  EXPECT_EQ(db_->count("command", 0, 2), 0);
  EXPECT_EQ(core_->counts().rejected, 4u);
}

TEST_F(RecorderCoreTest, MalformedIlcInputsAreRejected) {
  auto input = [](std::vector<double> u) {
    ilc::IlcInput in;
    in.plant_id(0);
    in.iteration(1);
    in.sample_time(0.1);
    in.u(std::move(u));
    return in;
  };
  Received r = core_->onIlcInput(input(std::vector<double>(kN - 1, 0.5)));
  EXPECT_EQ(r.field, "u.size");
  EXPECT_EQ(r.value, std::to_string(kN - 1));
  r = core_->onIlcInput(input(std::vector<double>(ilc::kMaxTrialSamples, 0.5)));
  EXPECT_EQ(r.field, "u.size");
  std::vector<double> nan_u(kN, 0.5);
  nan_u[2] = kNaN;
  r = core_->onIlcInput(input(nan_u));
  EXPECT_EQ(r.field, "u[2]");
  EXPECT_EQ(r.value, "nan");
  std::vector<double> big(kN, 0.5);
  big[6] = 11.0;
  r = core_->onIlcInput(input(big));
  EXPECT_EQ(r.field, "u[6]");
  EXPECT_NE(r.why.find("u_max"), std::string::npos) << r.why;
  ilc::IlcInput off_t = input(std::vector<double>(kN, 0.5));
  off_t.sample_time(0.2);
  r = core_->onIlcInput(off_t);
  EXPECT_EQ(r.field, "sample_time");
  EXPECT_EQ(core_->counts().rejected, 5u);
  EXPECT_EQ(db_->count("ilc_input", 0, 1), 0);
  // The real input is not shadowed by any of them.
  EXPECT_EQ(core_->onIlcInput(input(std::vector<double>(kN, 0.25))).verdict, Verdict::kStored);
  EXPECT_EQ(db_->count("ilc_input", 0, 1), kN);
}

TEST_F(RecorderCoreTest, MalformedTrialRecordsAreRejectedAndTheRowStays) {
  ilc::PlantTrial short_completed = plantTrial(0, 0, 1.0);
  short_completed.theta_a_encoder().resize(kN - 3);
  Received r = core_->onPlantTrial(short_completed);
  EXPECT_EQ(r.verdict, Verdict::kRejected);
  EXPECT_EQ(r.field, "theta_a_encoder.size");
  ilc::PlantTrial nan_record = plantTrial(0, 0, 1.0);
  nan_record.arm_acc()[7] = kNaN;
  r = core_->onPlantTrial(nan_record);
  EXPECT_EQ(r.field, "arm_acc[7]");
  ilc::PlantTrial unknown = plantTrial(0, 0, 1.0);
  unknown.outcome(static_cast<ilc::TrialOutcome>(9));
  r = core_->onPlantTrial(unknown);
  EXPECT_EQ(r.field, "outcome");
  EXPECT_EQ(r.value, "9");
  ilc::EstimateTrial bad_missing = estimateTrial(0, 0);
  bad_missing.missing({6, 4});
  r = core_->onEstimateTrial(bad_missing);
  EXPECT_EQ(r.field, "missing[1]");
  EXPECT_EQ(db_->count("plant_trial", 0, 0), 0);

  core_->onPlantTrial(plantTrial(0, 0, 1.0));
  ASSERT_EQ(core_->onEstimateTrial(estimateTrial(0, 0)).trial_rows, std::vector<std::int32_t>{0});
  // Once the row is written, another record of the trial (a stale or duplicated one) is refused
  // and the row keeps the real numbers.
  r = core_->onPlantTrial(plantTrial(0, 0, 0.5));
  EXPECT_EQ(r.verdict, Verdict::kRejected);
  EXPECT_EQ(r.field, "trial");
  r = core_->onEstimateTrial(estimateTrial(0, 0));
  EXPECT_EQ(r.verdict, Verdict::kRejected);
  const auto rows = db_->trial_rows(0);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_NEAR(rows[0].max_error_encoder, 0.3, 1e-12);
}

TEST_F(RecorderCoreTest, MalformedControlStateAndStatusAreRejected) {
  ilc::TrialControl unknown = control(0, ilc::TRIAL_RESET);
  unknown.command(static_cast<ilc::TrialCommandKind>(42));
  Received r = core_->onTrialControl(unknown, 1);
  EXPECT_EQ(r.field, "command");
  EXPECT_EQ(r.value, "42");
  ilc::TrialControl wrong_n = control(0, ilc::TRIAL_RESET);
  wrong_n.samples(kN + 1);
  EXPECT_EQ(core_->onTrialControl(wrong_n, 2).field, "samples");
  EXPECT_EQ(core_->onTrialControl(control(-4, ilc::TRIAL_START), 3).field, "trial");
  // A START of an earlier trial than the latest started is stale: it deletes nothing.
  core_->onTrialControl(control(1, ilc::TRIAL_START), 4);
  core_->onSensor(sensor(0, 0, 0, 1.0));
  r = core_->onTrialControl(control(0, ilc::TRIAL_START), 5);
  EXPECT_EQ(r.verdict, Verdict::kRejected);
  EXPECT_EQ(r.field, "trial");
  EXPECT_EQ(db_->count("sensor", 0, 0), 1);

  ilc::TrialState st;
  st.plant_id(0);
  st.trial(1);
  st.phase(static_cast<ilc::TrialPhase>(17));
  st.index(0);
  EXPECT_EQ(core_->onTrialState(st, 6).field, "phase");
  st.phase(ilc::PHASE_READY);
  st.index(kN + 5);
  EXPECT_EQ(core_->onTrialState(st, 7).field, "index");

  ilc::ServiceStatus status;
  status.role(static_cast<ilc::ServiceRole>(99));
  status.plant_id(0);
  EXPECT_EQ(core_->onStatus(status).field, "role");
  status.role(ilc::ROLE_PLANT);
  status.ready_trial(-9);
  EXPECT_EQ(core_->onStatus(status).field, "ready_trial");
  EXPECT_EQ(core_->counts().rejected, 8u);
  EXPECT_EQ(db_->control_rows().size(), 1u) << "only START 1 was stored";
  EXPECT_TRUE(db_->trial_state_rows().empty());
  EXPECT_TRUE(db_->status_rows().empty());
}

// The controller's stale-timeout 0 V (sensor_stamp_ns 0) answers no sample: not stored, so
// the real command for that index still is.
TEST_F(RecorderCoreTest, AStaleTimeoutCommandIsNotStored) {
  ASSERT_EQ(core_->onTrialControl(control(0, ilc::TRIAL_START), 1).verdict, Verdict::kStored);
  ilc::ActuatorCommand stale;
  stale.plant_id(0);
  stale.trial(0);
  stale.index(4);
  const Received r = core_->onCommand(stale);
  EXPECT_EQ(r.verdict, Verdict::kRejected);
  EXPECT_EQ(r.field, "sensor_stamp_ns");
  ilc::ActuatorCommand real = stale;
  real.sensor_stamp_ns(5004);
  real.u(0.3);
  EXPECT_EQ(core_->onCommand(real).verdict, Verdict::kStored);
  EXPECT_EQ(db_->command_rows(0, 0).size(), 1u);
}

// A recorder restarted on the database of the run: the trial rows it finds count as written
// (ratios against trial 0, the highest row), and the records of trials it missed, delivered
// again before the controls that reach them, are held and then stored.
TEST_F(RecorderCoreTest, ARestartedRecorderResumesAndBackFills) {
  for (int k = 0; k <= 1; ++k) {
    core_->onTrialControl(control(k, ilc::TRIAL_START), 1);
    core_->onPlantTrial(plantTrial(0, k, k == 0 ? 1.0 : 0.5));
    core_->onEstimateTrial(estimateTrial(0, k));
  }
  ASSERT_EQ(core_->highestTrialRow(0), 1);
  db_->flush();
  core_.reset();  // the recorder is killed ...
  core_ = std::make_unique<RecorderCore>(*db_, smallConfig(), std::set<std::uint32_t>{0});
  EXPECT_EQ(core_->counts().resumed_rows, 2u);
  EXPECT_EQ(core_->highestTrialRow(0), 1);
  // ... while trials 2 to 4 ran. Their records come first (the record history), trial 2's
  // is the next one and is taken at once; 3 and 4 are held.
  for (int k = 2; k <= 4; ++k) {
    EXPECT_EQ(core_->onPlantTrial(plantTrial(0, k, 0.25)).verdict, Verdict::kStored) << k;
    EXPECT_EQ(core_->onEstimateTrial(estimateTrial(0, k)).verdict, Verdict::kStored) << k;
  }
  EXPECT_EQ(core_->highestTrialRow(0), 2);
  EXPECT_EQ(core_->counts().deferred, 4u);
  // A record far beyond any trial is not held.
  EXPECT_EQ(core_->onPlantTrial(plantTrial(0, 1000, 0.25)).verdict, Verdict::kRejected);
  // EXPERIMENT_DONE with K = 4: the held records are due.
  const Received done = core_->onTrialControl(control(4, ilc::EXPERIMENT_DONE), 9);
  EXPECT_EQ(done.verdict, Verdict::kStored);
  EXPECT_EQ(core_->highestTrialRow(0), 4);
  EXPECT_TRUE(core_->missingTrials(0, 4).empty());
  const std::vector<recorder_db::TrialRow> rows = db_->trial_rows(0);
  ASSERT_EQ(rows.size(), 5u);
  EXPECT_NEAR(rows[4].ratio, 0.25, 1e-12);  // against trial 0's row from before the restart
  EXPECT_EQ(core_->missingTrials(0, 6), (std::vector<std::int32_t>{5, 6}));
}

// The controller's command record fills the command rows the live stream missed; a live row
// stays as it arrived, an index no command answered stays empty.
TEST_F(RecorderCoreTest, CommandRecordFillsTheGapsOfTheLiveCommands) {
  core_->onTrialControl(control(1, ilc::TRIAL_START), 1);
  ilc::ActuatorCommand live;
  live.plant_id(0);
  live.trial(1);
  live.index(3);
  live.sensor_stamp_ns(1'000'410);
  live.u_fb(9.0);  // differs from the record's, to tell which row is kept
  live.u_ilc(0.0);
  live.u(9.0);
  ASSERT_EQ(core_->onCommand(live).verdict, Verdict::kStored);
  ASSERT_EQ(core_->onPlantTrial(plantTrial(0, 1, 1.0)).verdict, Verdict::kStored);
  EXPECT_FALSE(core_->hasCommandRecord(0, 1));
  const Received r = core_->onCommandTrial(commandTrial(0, 1, {5}));
  EXPECT_EQ(r.verdict, Verdict::kStored) << r.field << " = " << r.value << ": " << r.why;
  EXPECT_TRUE(core_->hasCommandRecord(0, 1));
  const auto rows = db_->command_rows(0, 1);
  ASSERT_EQ(rows.size(), static_cast<std::size_t>(kN - 1));  // all but index 5
  for (const recorder_db::CommandRow& row : rows) {
    SCOPED_TRACE("index " + std::to_string(row.idx));
    EXPECT_NE(row.idx, 5u);
    if (row.idx == 3) {
      EXPECT_EQ(row, (recorder_db::CommandRow{0, 1, 3, 1'000'410, 9.0, 0.0, 9.0}));
    } else {
      EXPECT_EQ(row.sensor_stamp_ns, 1'000'110u + 100u * row.idx);
      EXPECT_EQ(row.u, 0.5 * row.idx);
    }
  }
  // 8 of the 9 rows came from the record; the sensor and estimate rows from theirs.
  const RecorderCore::FilledRows filled = core_->filledRows(0);
  EXPECT_EQ(filled.command, 8u);
  EXPECT_EQ(filled.sensor, static_cast<std::uint64_t>(kN + 1));
  EXPECT_EQ(filled.estimate, 0u);
  // The same record again is a duplicate.
  const Received again = core_->onCommandTrial(commandTrial(0, 1, {5}));
  EXPECT_EQ(again.verdict, Verdict::kRejected);
  EXPECT_EQ(again.field, "trial");
}

// A command record that comes before the plant's record of its attempt is held until that
// PlantTrial is in (they are different topics from different processes).
TEST_F(RecorderCoreTest, CommandRecordWaitsForThePlantsRecordOfTheAttempt) {
  core_->onTrialControl(control(0, ilc::TRIAL_START), 1);
  // A well-formed record of no attempt the plant ran (a stranger's), then the real one.
  ilc::CommandTrial foreign = commandTrial(0, 0);
  for (std::size_t t = 0; t < foreign.sensor_stamp_ns().size(); ++t)
    foreign.sensor_stamp_ns()[t] = t + 1;
  foreign.u()[0] = 7.0;
  EXPECT_EQ(core_->onCommandTrial(foreign).verdict, Verdict::kStored);
  EXPECT_EQ(core_->onCommandTrial(commandTrial(0, 0)).verdict, Verdict::kStored);
  EXPECT_EQ(db_->count("command", 0, 0), 0);
  EXPECT_FALSE(core_->hasCommandRecord(0, 0));
  // The plant's record: the real one is stored, the other is rejected.
  const Received r = core_->onPlantTrial(plantTrial(0, 0, 1.0));
  EXPECT_EQ(r.verdict, Verdict::kRejected);
  EXPECT_EQ(r.field, "trial") << r.why;
  EXPECT_EQ(db_->count("command", 0, 0), kN);
  EXPECT_TRUE(core_->hasCommandRecord(0, 0));
  EXPECT_EQ(db_->command_rows(0, 0)[0].u, 0.0);
  EXPECT_EQ(db_->count("trial_estimate", 0, 0), 0);  // (the PlantTrial itself was stored)
  EXPECT_EQ(db_->count("applied_input", 0, 0), kN);
}

// The record of the attempt that follows an aborted one can come before the repeat's START
// and before that attempt's PlantTrial: it waits through the repeat and fills the new attempt.
TEST_F(RecorderCoreTest, CommandRecordOfTheRepeatWaitsThroughTheRepeatedStart) {
  core_->onTrialControl(control(2, ilc::TRIAL_START), 1);
  ilc::PlantTrial aborted = plantTrial(0, 2, 1.0);
  aborted.outcome(ilc::TRIAL_ABORTED);
  aborted.end_ns(1'000'050);  // ended before any command of the record below
  aborted.theta_m().resize(1);
  aborted.arm_acc().resize(1);
  aborted.theta_a_encoder().resize(1);
  aborted.u().clear();
  ASSERT_EQ(core_->onPlantTrial(aborted).verdict, Verdict::kStored);
  ilc::PlantTrial repeat = plantTrial(0, 2, 1.0);
  repeat.start_ns(1'000'060);
  EXPECT_EQ(core_->onCommandTrial(commandTrial(0, 2)).verdict, Verdict::kStored);
  EXPECT_EQ(db_->count("command", 0, 2), 0);
  core_->onTrialControl(control(2, ilc::TRIAL_START), 2);  // the repeat
  ASSERT_EQ(core_->counts().repeats, 1u);
  EXPECT_EQ(core_->onPlantTrial(repeat).verdict, Verdict::kStored);
  EXPECT_EQ(db_->count("command", 0, 2), kN);
}

TEST_F(RecorderCoreTest, MalformedCommandRecordsAreRejectedNamingTheField) {
  core_->onTrialControl(control(0, ilc::TRIAL_START), 1);
  core_->onPlantTrial(plantTrial(0, 0, 1.0));
  const auto rejected = [&](const ilc::CommandTrial& c, const std::string& field,
                            const std::string& why_part) {
    const Received r = core_->onCommandTrial(c);
    EXPECT_EQ(r.verdict, Verdict::kRejected) << field;
    EXPECT_EQ(r.field, field);
    EXPECT_NE(r.why.find(why_part), std::string::npos) << r.why;
  };
  ilc::CommandTrial c = commandTrial(0, 0);
  c.u_fb().pop_back();
  rejected(c, "u_fb.size", "expected N = 10");
  c = commandTrial(0, 0);
  c.u()[2] = kNaN;
  rejected(c, "u[2]", "not finite");
  c = commandTrial(0, 0);
  c.sensor_stamp_ns()[4] = c.sensor_stamp_ns()[3];
  rejected(c, "sensor_stamp_ns[4]", "not after");
  // Stamps before the plant's start of the attempt: a record of an earlier attempt.
  c = commandTrial(0, 0);
  c.sensor_stamp_ns()[0] = 999'000;
  rejected(c, "sensor_stamp_ns[0]", "another attempt");
  // A trial beyond the next one, once trial 0 started, is deferred, not stored.
  EXPECT_EQ(core_->onCommandTrial(commandTrial(0, 5)).verdict, Verdict::kStored);
  EXPECT_EQ(db_->count("command", 0, 5), 0);
  EXPECT_EQ(db_->count("command", 0, 0), 0);
  EXPECT_EQ(core_->counts().rejected, 4u);
  // The real record is taken.
  EXPECT_EQ(core_->onCommandTrial(commandTrial(0, 0)).verdict, Verdict::kStored);
  EXPECT_EQ(db_->count("command", 0, 0), kN);
}

}  // namespace
}  // namespace flexarm::recorder
