// The well-formedness checks of the trial-scoped messages (services/protocol/record_checks):
// a well-formed message of each type passes; each rule, taken alone, rejects with the field,
// the value and why. N = 375 (paper.yaml: 6 s at T = 0.016 s).
#include "protocol/record_checks.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace flexarm::protocol {
namespace {

constexpr std::uint32_t kN = 375;
constexpr double kT = 0.016;
constexpr double kUMax = 10.0;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Every message below is well formed for N = kN; the tests break one thing at a time.
ilc::PlantTrial plantTrial(ilc::TrialOutcome outcome = ilc::TRIAL_COMPLETED) {
  ilc::PlantTrial m;
  m.plant_id(0);
  m.trial(3);
  m.attempt(2);
  m.outcome(outcome);
  m.theta_m(std::vector<double>(kN + 1, 0.5));
  m.arm_acc(std::vector<double>(kN + 1, -1.5));
  m.theta_a_encoder(std::vector<double>(kN + 1, 0.25));
  m.u(std::vector<double>(kN, 1.0));
  return m;
}

ilc::EstimateTrial estimateTrial() {
  ilc::EstimateTrial m;
  m.trial(3);
  m.attempt(1);
  m.estimator("accelerometer");
  m.theta_a_hat(std::vector<double>(kN + 1, 0.1));
  m.missing({0, 17, kN});
  return m;
}

ilc::CommandTrial commandTrial() {
  ilc::CommandTrial m;
  m.trial(3);
  m.attempt(1);
  std::vector<std::uint64_t> stamps(kN);
  for (std::uint32_t t = 0; t < kN; ++t) stamps[t] = 1000 + 16 * t;
  m.sensor_stamp_ns(stamps);
  m.u_fb(std::vector<double>(kN, 0.5));
  m.u_ilc(std::vector<double>(kN, -0.5));
  m.u(std::vector<double>(kN, 0.0));
  return m;
}

ilc::IlcInput ilcInput() {
  ilc::IlcInput m;
  m.iteration(4);
  m.sample_time(kT);
  m.u(std::vector<double>(kN, 0.3));
  return m;
}

ilc::SensorSample sensor(std::uint32_t index = 7) {
  ilc::SensorSample m;
  m.trial(3);
  m.attempt(1);
  m.index(index);
  m.stamp_ns(123456789);
  m.theta_m(0.1);
  m.arm_acc(-2.0);
  m.theta_a_encoder(0.09);
  return m;
}

ilc::ActuatorCommand command(std::uint32_t index = 7) {
  ilc::ActuatorCommand m;
  m.trial(3);
  m.attempt(1);
  m.index(index);
  m.sensor_stamp_ns(123456789);
  m.u_fb(0.2);
  m.u_ilc(0.1);
  m.u(0.3);
  return m;
}

ilc::ArmAngleEstimate armEstimate(std::uint32_t index = 7) {
  ilc::ArmAngleEstimate m;
  m.trial(3);
  m.attempt(1);
  m.index(index);
  m.theta_a_hat(0.08);
  return m;
}

ilc::TrialControl control(ilc::TrialCommandKind kind) {
  ilc::TrialControl m;
  m.trial(3);
  m.attempt(1);
  m.command(kind);
  m.samples(kN);
  return m;
}

ilc::TrialState state(ilc::TrialPhase phase) {
  ilc::TrialState m;
  m.trial(3);
  m.attempt(1);
  m.phase(phase);
  m.index(0);
  return m;
}

// The rejection's field, value and why; a failure names what came instead.
void expectRejected(const std::optional<Rejection>& r, const std::string& field,
                    const std::string& value, const std::string& why) {
  ASSERT_TRUE(r.has_value()) << "accepted; expected " << field << " = " << value << ": " << why;
  EXPECT_EQ(r->field, field) << r->text();
  EXPECT_EQ(r->value, value) << r->text();
  EXPECT_EQ(r->why, why) << r->text();
}

// Only the field (the why is checked exactly elsewhere).
void expectField(const std::optional<Rejection>& r, const std::string& field) {
  ASSERT_TRUE(r.has_value()) << "accepted; expected a rejection of " << field;
  EXPECT_EQ(r->field, field) << r->text();
}

void expectAccepted(const std::optional<Rejection>& r) {
  EXPECT_FALSE(r.has_value()) << r->topic << ": " << r->text();
}

// ---------------------------------------------------------------------------------------------
// PlantTrial

TEST(CheckPlantTrial, AcceptsACompletedTrialOfNPlus1Samples) {
  expectAccepted(checkPlantTrial(plantTrial(), kN));
}

TEST(CheckPlantTrial, AcceptsAnAbortedTrialWithTheSamplesItGotTo) {
  ilc::PlantTrial m = plantTrial(ilc::TRIAL_ABORTED);
  m.reason("no command for t = 3 within 2 s");
  m.theta_m().resize(4);
  m.arm_acc().resize(4);
  m.theta_a_encoder().resize(4);
  m.u().resize(3);
  expectAccepted(checkPlantTrial(m, kN));
  // Nothing at all (aborted before sample 0), and every sample (aborted after the last one).
  m.theta_m().clear();
  m.arm_acc().clear();
  m.theta_a_encoder().clear();
  m.u().clear();
  expectAccepted(checkPlantTrial(m, kN));
  expectAccepted(checkPlantTrial(plantTrial(ilc::TRIAL_ABORTED), kN));
}

TEST(CheckPlantTrial, RejectsAttemptZero) {
  ilc::PlantTrial m = plantTrial();
  m.attempt(0);
  const auto r = checkPlantTrial(m, kN);
  expectRejected(r, "attempt", "0", "attempts start at 1");
  EXPECT_EQ(r->topic, "flexarm/plant_trial");
  EXPECT_EQ(r->text(), "attempt = 0: attempts start at 1");
  // Aborted records too.
  m.outcome(ilc::TRIAL_ABORTED);
  expectRejected(checkPlantTrial(m, kN), "attempt", "0", "attempts start at 1");
}

TEST(CheckPlantTrial, RejectsAnUnknownOutcome) {
  ilc::PlantTrial m = plantTrial();
  m.outcome(static_cast<ilc::TrialOutcome>(7));
  expectRejected(checkPlantTrial(m, kN), "outcome", "7", "unknown outcome");
}

TEST(CheckPlantTrial, RejectsACompletedTrialWithASeriesOfTheWrongLength) {
  for (const char* name : {"theta_m", "arm_acc", "theta_a_encoder"}) {
    SCOPED_TRACE(name);
    for (const std::size_t size : {std::size_t{0}, std::size_t{kN}, std::size_t{kN + 2}}) {
      ilc::PlantTrial m = plantTrial();
      std::vector<double>& v = std::string(name) == "theta_m"   ? m.theta_m()
                               : std::string(name) == "arm_acc" ? m.arm_acc()
                                                                : m.theta_a_encoder();
      v.assign(size, 0.0);
      expectRejected(checkPlantTrial(m, kN), std::string(name) + ".size", std::to_string(size),
                     "expected N + 1 = 376");
    }
  }
  for (const std::size_t size : {std::size_t{kN - 1}, std::size_t{kN + 1}}) {
    ilc::PlantTrial m = plantTrial();
    m.u().assign(size, 0.0);
    expectRejected(checkPlantTrial(m, kN), "u.size", std::to_string(size), "expected N = 375");
  }
}

TEST(CheckPlantTrial, RejectsAnAbortedTrialWithMoreThanNPlus1Samples) {
  ilc::PlantTrial m = plantTrial(ilc::TRIAL_ABORTED);
  m.arm_acc().resize(kN + 2, 0.0);
  expectRejected(checkPlantTrial(m, kN), "arm_acc.size", "377", "expected at most N + 1 = 376");
  m = plantTrial(ilc::TRIAL_ABORTED);
  m.u().resize(kN + 1, 0.0);
  expectRejected(checkPlantTrial(m, kN), "u.size", "376", "expected at most N = 375");
}

TEST(CheckPlantTrial, RejectsAValueThatIsNotFinite) {
  struct Case {
    const char* name;
    double value;
    const char* printed;
  };
  for (const Case c : {Case{"theta_m", kNaN, "nan"}, Case{"arm_acc", kInf, "inf"},
                       Case{"theta_a_encoder", -kInf, "-inf"}, Case{"u", kNaN, "nan"}}) {
    SCOPED_TRACE(c.name);
    for (const std::size_t t : {std::size_t{0}, std::size_t{17}, std::size_t{kN - 1}}) {
      ilc::PlantTrial m = plantTrial();
      const std::string name = c.name;
      std::vector<double>& v = name == "theta_m"   ? m.theta_m()
                               : name == "arm_acc" ? m.arm_acc()
                               : name == "u"       ? m.u()
                                                   : m.theta_a_encoder();
      v[t] = c.value;
      expectRejected(checkPlantTrial(m, kN), name + "[" + std::to_string(t) + "]", c.printed,
                     "not finite");
    }
  }
  // Sample N of the three measured series, and a value of an aborted trial's shorter series.
  ilc::PlantTrial m = plantTrial();
  m.theta_a_encoder()[kN] = kInf;
  expectRejected(checkPlantTrial(m, kN), "theta_a_encoder[375]", "inf", "not finite");
  m = plantTrial(ilc::TRIAL_ABORTED);
  m.theta_m().resize(10);
  m.theta_m()[9] = kNaN;
  expectRejected(checkPlantTrial(m, kN), "theta_m[9]", "nan", "not finite");
}

TEST(CheckPlantTrial, ReportsTheFirstProblemInFieldOrder) {
  ilc::PlantTrial m = plantTrial();
  m.attempt(0);
  m.outcome(static_cast<ilc::TrialOutcome>(9));
  m.theta_m()[3] = kNaN;
  expectField(checkPlantTrial(m, kN), "attempt");
  m.attempt(1);
  expectField(checkPlantTrial(m, kN), "outcome");
  m.outcome(ilc::TRIAL_COMPLETED);
  m.u()[0] = kNaN;
  expectField(checkPlantTrial(m, kN), "theta_m[3]");
  m.theta_m()[3] = 0.0;
  expectField(checkPlantTrial(m, kN), "u[0]");
}

TEST(CheckPlantTrial, UsesTheNItIsGiven) {
  // The identification trial: N_id = 6250 (100 s at T = 0.016 s).
  constexpr std::uint32_t kNid = 6250;
  ilc::PlantTrial m = plantTrial();
  m.trial(-1);
  expectRejected(checkPlantTrial(m, kNid), "theta_m.size", "376", "expected N + 1 = 6251");
  m.theta_m().assign(kNid + 1, 0.0);
  m.arm_acc().assign(kNid + 1, 0.0);
  m.theta_a_encoder().assign(kNid + 1, 0.0);
  m.u().assign(kNid, 0.0);
  expectAccepted(checkPlantTrial(m, kNid));
}

// ---------------------------------------------------------------------------------------------
// EstimateTrial

TEST(CheckEstimateTrial, AcceptsAWellFormedRecord) {
  expectAccepted(checkEstimateTrial(estimateTrial(), kN));
  ilc::EstimateTrial m = estimateTrial();
  m.missing().clear();
  expectAccepted(checkEstimateTrial(m, kN));
  // Every sample missing: N + 1 indices 0 .. N.
  std::vector<std::uint32_t> all(kN + 1);
  for (std::uint32_t t = 0; t <= kN; ++t) all[t] = t;
  m.missing(all);
  expectAccepted(checkEstimateTrial(m, kN));
}

TEST(CheckEstimateTrial, RejectsAttemptZero) {
  ilc::EstimateTrial m = estimateTrial();
  m.attempt(0);
  const auto r = checkEstimateTrial(m, kN);
  expectRejected(r, "attempt", "0", "attempts start at 1");
  EXPECT_EQ(r->topic, "flexarm/estimate_trial");
}

TEST(CheckEstimateTrial, RejectsAnEstimateOfTheWrongLengthOrNotFinite) {
  for (const std::size_t size : {std::size_t{0}, std::size_t{kN}, std::size_t{kN + 2}}) {
    ilc::EstimateTrial m = estimateTrial();
    m.theta_a_hat().assign(size, 0.0);
    expectRejected(checkEstimateTrial(m, kN), "theta_a_hat.size", std::to_string(size),
                   "expected N + 1 = 376");
  }
  ilc::EstimateTrial m = estimateTrial();
  m.theta_a_hat()[kN] = -kInf;
  expectRejected(checkEstimateTrial(m, kN), "theta_a_hat[375]", "-inf", "not finite");
  m = estimateTrial();
  m.theta_a_hat()[0] = kNaN;
  expectRejected(checkEstimateTrial(m, kN), "theta_a_hat[0]", "nan", "not finite");
}

TEST(CheckEstimateTrial, RejectsMissingIndicesTooManyBeyondNOrNotIncreasing) {
  ilc::EstimateTrial m = estimateTrial();
  m.missing(std::vector<std::uint32_t>(kN + 2, 0));
  expectRejected(checkEstimateTrial(m, kN), "missing.size", "377", "more than N + 1 = 376 indices");
  m.missing({2, kN + 1});
  expectRejected(checkEstimateTrial(m, kN), "missing[1]", "376",
                 "beyond the trial's last sample N = 375");
  m.missing({kN + 9});
  expectRejected(checkEstimateTrial(m, kN), "missing[0]", "384",
                 "beyond the trial's last sample N = 375");
  m.missing({9, 4});
  expectRejected(checkEstimateTrial(m, kN), "missing[1]", "4", "not above the previous index 9");
  m.missing({1, 5, 5});
  expectRejected(checkEstimateTrial(m, kN), "missing[2]", "5", "not above the previous index 5");
}

// ---------------------------------------------------------------------------------------------
// CommandTrial

TEST(CheckCommandTrial, AcceptsAWellFormedRecordAndUnansweredSamples) {
  expectAccepted(checkCommandTrial(commandTrial(), kN));
  // Stamp 0: no command answered that sample (its values are 0); the others still increase.
  ilc::CommandTrial m = commandTrial();
  m.sensor_stamp_ns()[0] = 0;
  m.sensor_stamp_ns()[10] = 0;
  m.sensor_stamp_ns()[kN - 1] = 0;
  expectAccepted(checkCommandTrial(m, kN));
  m.sensor_stamp_ns().assign(kN, 0);
  expectAccepted(checkCommandTrial(m, kN));
}

TEST(CheckCommandTrial, RejectsAttemptZero) {
  ilc::CommandTrial m = commandTrial();
  m.attempt(0);
  const auto r = checkCommandTrial(m, kN);
  expectRejected(r, "attempt", "0", "attempts start at 1");
  EXPECT_EQ(r->topic, "flexarm/command_trial");
}

TEST(CheckCommandTrial, RejectsASequenceOfTheWrongLength) {
  for (const char* name : {"sensor_stamp_ns", "u_fb", "u_ilc", "u"}) {
    SCOPED_TRACE(name);
    for (const std::size_t size : {std::size_t{kN - 3}, std::size_t{kN + 1}}) {
      ilc::CommandTrial m = commandTrial();
      const std::string n = name;
      if (n == "sensor_stamp_ns") m.sensor_stamp_ns().resize(size, 0);
      if (n == "u_fb") m.u_fb().resize(size, 0.0);
      if (n == "u_ilc") m.u_ilc().resize(size, 0.0);
      if (n == "u") m.u().resize(size, 0.0);
      expectRejected(checkCommandTrial(m, kN), n + ".size", std::to_string(size),
                     "expected N = 375");
    }
  }
}

TEST(CheckCommandTrial, RejectsAValueThatIsNotFinite) {
  ilc::CommandTrial m = commandTrial();
  m.u_fb()[9] = kInf;
  expectRejected(checkCommandTrial(m, kN), "u_fb[9]", "inf", "not finite");
  m = commandTrial();
  m.u_ilc()[0] = -kInf;
  expectRejected(checkCommandTrial(m, kN), "u_ilc[0]", "-inf", "not finite");
  m = commandTrial();
  m.u()[kN - 1] = kNaN;
  expectRejected(checkCommandTrial(m, kN), "u[374]", "nan", "not finite");
}

TEST(CheckCommandTrial, RejectsStampsThatDoNotIncrease) {
  ilc::CommandTrial m = commandTrial();
  m.sensor_stamp_ns()[6] = m.sensor_stamp_ns()[5];  // 1080
  expectRejected(checkCommandTrial(m, kN), "sensor_stamp_ns[6]", "1080",
                 "not after the stamp 1080 of an earlier command's sample");
  m = commandTrial();
  m.sensor_stamp_ns()[20] = 5;
  expectRejected(checkCommandTrial(m, kN), "sensor_stamp_ns[20]", "5",
                 "not after the stamp 1304 of an earlier command's sample");
  // Across unanswered samples: the stamp is compared with the last non-zero one.
  m = commandTrial();
  m.sensor_stamp_ns()[4] = 0;
  m.sensor_stamp_ns()[5] = 0;
  m.sensor_stamp_ns()[6] = 1040;  // below the stamp of sample 3, 1000 + 16 * 3 = 1048
  expectRejected(checkCommandTrial(m, kN), "sensor_stamp_ns[6]", "1040",
                 "not after the stamp 1048 of an earlier command's sample");
}

// ---------------------------------------------------------------------------------------------
// IlcInput

TEST(CheckIlcInput, AcceptsAWellFormedInput) {
  expectAccepted(checkIlcInput(ilcInput(), kN, kT, kUMax));
  ilc::IlcInput m = ilcInput();
  m.iteration(0);
  m.u()[0] = kUMax;  // |u| = u_max is allowed
  m.u()[1] = -kUMax;
  m.sample_time(kT + 5e-13);  // within 1e-12 s
  expectAccepted(checkIlcInput(m, kN, kT, kUMax));
}

TEST(CheckIlcInput, RejectsANegativeIteration) {
  ilc::IlcInput m = ilcInput();
  m.iteration(-2);
  const auto r = checkIlcInput(m, kN, kT, kUMax);
  expectRejected(r, "iteration", "-2", "must be >= 0");
  EXPECT_EQ(r->topic, "flexarm/ilc_input");
}

// The purpose of the trial an input is for: an adjoint trial follows a learning trial of its
// iteration; a learning trial's iteration is at most its number; trial 0 is iteration 0.
TEST(CheckIlcInput, ChecksThePurposeAndTheLearningIteration) {
  ilc::IlcInput m = ilcInput();  // trial 4
  m.purpose(ilc::TRIAL_ADJOINT);
  m.learning_iteration(1);
  expectAccepted(checkIlcInput(m, kN, kT, kUMax));
  m.learning_iteration(4);
  expectRejected(checkIlcInput(m, kN, kT, kUMax), "learning_iteration", "4",
                 "outside 0 .. 3 for an adjoint trial 4");
  m.purpose(ilc::TRIAL_LEARNING);
  expectAccepted(checkIlcInput(m, kN, kT, kUMax));
  m.learning_iteration(5);
  expectRejected(checkIlcInput(m, kN, kT, kUMax), "learning_iteration", "5",
                 "outside 0 .. 4 for a learning trial 4");
  m.learning_iteration(-1);
  expectRejected(checkIlcInput(m, kN, kT, kUMax), "learning_iteration", "-1",
                 "outside 0 .. 4 for a learning trial 4");
  m.learning_iteration(0);
  m.purpose(static_cast<ilc::TrialPurpose>(9));
  expectRejected(checkIlcInput(m, kN, kT, kUMax), "purpose", "9", "unknown purpose");
  m.purpose(ilc::TRIAL_ADJOINT);
  m.iteration(0);
  expectRejected(checkIlcInput(m, kN, kT, kUMax), "purpose", "adjoint",
                 "trial 0 cannot be an adjoint trial");
}

TEST(CheckIlcInput, RejectsAnotherSampleTime) {
  ilc::IlcInput m = ilcInput();
  m.sample_time(kT * 31.0);
  // 0.016 * 31 and 0.016 with 17 significant digits.
  expectRejected(checkIlcInput(m, kN, kT, kUMax), "sample_time", "0.496",
                 "differs from the configured sample time 0.016");
  m.sample_time(kT + 2e-12);  // beyond 1e-12 s; 17 significant digits show it
  expectRejected(checkIlcInput(m, kN, kT, kUMax), "sample_time", "0.016000000002000001",
                 "differs from the configured sample time 0.016");
  m.sample_time(kNaN);
  expectRejected(checkIlcInput(m, kN, kT, kUMax), "sample_time", "nan",
                 "differs from the configured sample time 0.016");
}

TEST(CheckIlcInput, RejectsUOfTheWrongLengthNotFiniteOrBeyondUMax) {
  for (const std::size_t size : {std::size_t{0}, std::size_t{kN - 1}, std::size_t{kN + 1}}) {
    ilc::IlcInput m = ilcInput();
    m.u().assign(size, 0.0);
    expectRejected(checkIlcInput(m, kN, kT, kUMax), "u.size", std::to_string(size),
                   "expected N = 375");
  }
  ilc::IlcInput m = ilcInput();
  m.u()[5] = kNaN;
  expectRejected(checkIlcInput(m, kN, kT, kUMax), "u[5]", "nan", "not finite");
  m = ilcInput();
  m.u()[3] = 10.3;  // printed with 17 significant digits: 10.300000000000001
  expectRejected(checkIlcInput(m, kN, kT, kUMax), "u[3]", "10.300000000000001",
                 "exceeds controller.u_max = 10");
  m = ilcInput();
  m.u()[kN - 1] = -50.0;
  expectRejected(checkIlcInput(m, kN, kT, kUMax), "u[374]", "-50", "exceeds controller.u_max = 10");
  // A value that is not finite is named as such, also where a later value exceeds u_max.
  m = ilcInput();
  m.u()[2] = 50.0;
  m.u()[8] = kInf;
  expectRejected(checkIlcInput(m, kN, kT, kUMax), "u[8]", "inf", "not finite");
}

// ---------------------------------------------------------------------------------------------
// Loop samples

TEST(CheckSensorSample, AcceptsSamplesZeroToN) {
  expectAccepted(checkSensorSample(sensor(0), kN));
  expectAccepted(checkSensorSample(sensor(kN), kN));
  ilc::SensorSample m = sensor();
  m.trial(-1);  // the identification trial: the check does not judge the trial number
  m.stamp_ns(0);
  expectAccepted(checkSensorSample(m, kN));
}

TEST(CheckSensorSample, RejectsAttemptZeroAnIndexBeyondNAndValuesNotFinite) {
  ilc::SensorSample m = sensor();
  m.attempt(0);
  const auto r = checkSensorSample(m, kN);
  expectRejected(r, "attempt", "0", "attempts start at 1");
  EXPECT_EQ(r->topic, "flexarm/sensor");
  expectRejected(checkSensorSample(sensor(kN + 1), kN), "index", "376",
                 "beyond the trial's last sample N = 375");
  m = sensor();
  m.theta_m(kNaN);
  expectRejected(checkSensorSample(m, kN), "theta_m", "nan", "not finite");
  m = sensor();
  m.arm_acc(kInf);
  expectRejected(checkSensorSample(m, kN), "arm_acc", "inf", "not finite");
  m = sensor();
  m.theta_a_encoder(-kInf);
  expectRejected(checkSensorSample(m, kN), "theta_a_encoder", "-inf", "not finite");
}

TEST(CheckActuatorCommand, AcceptsCommandsForSamplesZeroToNMinus1) {
  expectAccepted(checkActuatorCommand(command(0), kN));
  expectAccepted(checkActuatorCommand(command(kN - 1), kN));
  // The controller's stale-timeout command: stamp 0, 0 V; well formed.
  ilc::ActuatorCommand m = command();
  m.sensor_stamp_ns(0);
  m.u_fb(0.0);
  m.u_ilc(0.0);
  m.u(0.0);
  expectAccepted(checkActuatorCommand(m, kN));
}

TEST(CheckActuatorCommand, RejectsAttemptZeroAnIndexOfNOrMoreAndValuesNotFinite) {
  ilc::ActuatorCommand m = command();
  m.attempt(0);
  const auto r = checkActuatorCommand(m, kN);
  expectRejected(r, "attempt", "0", "attempts start at 1");
  EXPECT_EQ(r->topic, "flexarm/command");
  expectRejected(checkActuatorCommand(command(kN), kN), "index", "375",
                 "beyond the trial's last command, for sample N - 1 = 374");
  expectField(checkActuatorCommand(command(kN + 3), kN), "index");
  m = command();
  m.u_fb(kInf);
  expectRejected(checkActuatorCommand(m, kN), "u_fb", "inf", "not finite");
  m = command();
  m.u_ilc(-kInf);
  expectRejected(checkActuatorCommand(m, kN), "u_ilc", "-inf", "not finite");
  m = command();
  m.u(kNaN);
  expectRejected(checkActuatorCommand(m, kN), "u", "nan", "not finite");
}

TEST(CheckArmAngleEstimate, AcceptsSamplesZeroToNAndRejectsTheRest) {
  expectAccepted(checkArmAngleEstimate(armEstimate(0), kN));
  expectAccepted(checkArmAngleEstimate(armEstimate(kN), kN));
  ilc::ArmAngleEstimate m = armEstimate();
  m.attempt(0);
  const auto r = checkArmAngleEstimate(m, kN);
  expectRejected(r, "attempt", "0", "attempts start at 1");
  EXPECT_EQ(r->topic, "flexarm/arm_estimate");
  expectRejected(checkArmAngleEstimate(armEstimate(kN + 1), kN), "index", "376",
                 "beyond the trial's last sample N = 375");
  m = armEstimate();
  m.theta_a_hat(kNaN);
  expectRejected(checkArmAngleEstimate(m, kN), "theta_a_hat", "nan", "not finite");
}

TEST(CheckLoopSamples, ReportTheFirstProblemInFieldOrder) {
  ilc::SensorSample s = sensor(kN + 1);
  s.attempt(0);
  s.theta_m(kNaN);
  expectField(checkSensorSample(s, kN), "attempt");
  s.attempt(1);
  expectField(checkSensorSample(s, kN), "index");
  s.index(0);
  s.arm_acc(kInf);
  expectField(checkSensorSample(s, kN), "theta_m");
  ilc::ActuatorCommand c = command(kN);
  c.u(kNaN);
  expectField(checkActuatorCommand(c, kN), "index");
}

// ---------------------------------------------------------------------------------------------
// TrialControl and TrialState

TEST(CheckTrialControl, AcceptsEveryCommand) {
  for (const ilc::TrialCommandKind kind : {ilc::TRIAL_START, ilc::TRIAL_STOP, ilc::TRIAL_ABORT,
                                           ilc::TRIAL_RESET, ilc::EXPERIMENT_DONE}) {
    expectAccepted(checkTrialControl(control(kind), kN));
  }
}

TEST(CheckTrialControl, ChecksThePurposeOfResetAndStart) {
  for (const ilc::TrialCommandKind kind : {ilc::TRIAL_RESET, ilc::TRIAL_START}) {
    ilc::TrialControl m = control(kind);  // trial 3
    m.purpose(ilc::TRIAL_ADJOINT);
    m.iteration(1);
    expectAccepted(checkTrialControl(m, kN));
    m.iteration(3);
    expectRejected(checkTrialControl(m, kN), "iteration", "3",
                   "outside 0 .. 2 for an adjoint trial 3");
    m.purpose(static_cast<ilc::TrialPurpose>(5));
    expectRejected(checkTrialControl(m, kN), "purpose", "5", "unknown purpose");
    m.trial(-1);  // the identification trial
    m.purpose(ilc::TRIAL_ADJOINT);
    expectRejected(checkTrialControl(m, kN), "purpose", "adjoint",
                   "the identification trial (trial < 0) has no adjoint");
  }
  ilc::TrialControl done = control(ilc::EXPERIMENT_DONE);
  done.purpose(static_cast<ilc::TrialPurpose>(5));
  expectAccepted(checkTrialControl(done, kN));  // a command of no trial: not checked
}

TEST(CheckTrialControl, RejectsAnUnknownCommand) {
  ilc::TrialControl m = control(static_cast<ilc::TrialCommandKind>(99));
  const auto r = checkTrialControl(m, kN);
  expectRejected(r, "command", "99", "unknown command");
  EXPECT_EQ(r->topic, "flexarm/trial_control");
}

TEST(CheckTrialControl, RequiresAnAttemptAndNForResetAndStartOnly) {
  for (const ilc::TrialCommandKind kind : {ilc::TRIAL_RESET, ilc::TRIAL_START}) {
    ilc::TrialControl m = control(kind);
    m.attempt(0);
    expectRejected(checkTrialControl(m, kN), "attempt", "0", "attempts start at 1");
    m = control(kind);
    m.samples(kN + 1);
    expectRejected(checkTrialControl(m, kN), "samples", "376", "expected N = 375");
    m.samples(0);
    expectRejected(checkTrialControl(m, kN), "samples", "0", "expected N = 375");
  }
  // STOP, ABORT and EXPERIMENT_DONE may carry attempt 0 and any samples.
  for (const ilc::TrialCommandKind kind :
       {ilc::TRIAL_STOP, ilc::TRIAL_ABORT, ilc::EXPERIMENT_DONE}) {
    ilc::TrialControl m = control(kind);
    m.attempt(0);
    m.samples(0);
    expectAccepted(checkTrialControl(m, kN));
  }
  // The identification trial carries its own N.
  ilc::TrialControl m = control(ilc::TRIAL_RESET);
  m.trial(-1);
  m.samples(6250);
  expectAccepted(checkTrialControl(m, 6250));
  expectRejected(checkTrialControl(m, kN), "samples", "6250", "expected N = 375");
}

TEST(CheckTrialState, AcceptsEveryPhaseAndIndicesZeroToN) {
  for (const ilc::TrialPhase phase :
       {ilc::PHASE_IDLE, ilc::PHASE_RESETTING, ilc::PHASE_READY, ilc::PHASE_RUNNING,
        ilc::PHASE_COMPLETED, ilc::PHASE_ABORTED}) {
    ilc::TrialState m = state(phase);
    expectAccepted(checkTrialState(m, kN));
    m.index(kN);
    expectAccepted(checkTrialState(m, kN));
  }
  // IDLE: a plant outside any trial has no attempt.
  ilc::TrialState m = state(ilc::PHASE_IDLE);
  m.trial(-1);
  m.attempt(0);
  expectAccepted(checkTrialState(m, kN));
}

TEST(CheckTrialState, RejectsAnUnknownPhaseAttemptZeroAndAnIndexBeyondN) {
  ilc::TrialState m = state(static_cast<ilc::TrialPhase>(42));
  const auto r = checkTrialState(m, kN);
  expectRejected(r, "phase", "42", "unknown phase");
  EXPECT_EQ(r->topic, "flexarm/trial_state");
  for (const ilc::TrialPhase phase : {ilc::PHASE_RESETTING, ilc::PHASE_READY, ilc::PHASE_RUNNING,
                                      ilc::PHASE_COMPLETED, ilc::PHASE_ABORTED}) {
    ilc::TrialState s = state(phase);
    s.attempt(0);
    expectRejected(checkTrialState(s, kN), "attempt", "0", "attempts start at 1");
  }
  for (const ilc::TrialPhase phase : {ilc::PHASE_IDLE, ilc::PHASE_RUNNING}) {
    ilc::TrialState s = state(phase);
    s.index(kN + 4);
    expectRejected(checkTrialState(s, kN), "index", "379",
                   "beyond the trial's last sample N = 375");
  }
}

// The text StatusReporter logs after the topic.
TEST(Rejection, TextIsFieldValueWhy) {
  ilc::PlantTrial m = plantTrial();
  m.theta_m()[7] = kNaN;
  const auto r = checkPlantTrial(m, kN);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->topic, "flexarm/plant_trial");
  EXPECT_EQ(r->text(), "theta_m[7] = nan: not finite");
}

}  // namespace
}  // namespace flexarm::protocol
