// EstimatorCore without DDS: live estimates against the per-trial recomputation and a direct
// ArmAngleEstimator run, the `missing` list, and the validation of samples and records.
#include "estimator/estimator_core.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "config/experiment_config.hpp"
#include "control/closed_loop.hpp"
#include "control/lqg.hpp"
#include "estimation/arm_angle_estimator.hpp"
#include "protocol/trial_control.hpp"
#include "reference/s_curve.hpp"

namespace flexarm::estimator {
namespace {

constexpr std::uint32_t kPlant = 2;

class EstimatorCoreTest : public ::testing::Test {
 protected:
  EstimatorCoreTest()
      : cfg_(loadExperimentConfig(FLEXARM_SOURCE_DIR "/deploy/config/paper.yaml")),
        n_(static_cast<std::uint32_t>(cfg_.trialSamples())) {
    // A trial of the nominal closed loop following the S-curve, with a deterministic ripple
    // on the accelerometer so that the estimators have something to filter.
    const LqgDesign lqg = designLqg(cfg_.model, cfg_.sample_time, cfg_.lqg);
    const ClosedLoop cl = composeClosedLoop(cfg_.model, cfg_.sample_time, lqg);
    const Eigen::VectorXd r = sampleSCurve(cfg_.reference, cfg_.sample_time).angle;
    Eigen::VectorXd z = Eigen::VectorXd::Zero(cl.A.rows());
    for (Eigen::Index t = 0; t < r.size(); ++t) {
      theta_m_.push_back(cl.C_motor.dot(z));
      arm_acc_.push_back(cl.C_arm_acc.dot(z) + 0.05 * std::sin(1.3 * static_cast<double>(t)));
      theta_a_.push_back(cl.C_arm.dot(z));
      z = cl.A * z + cl.B_ref * r(t);
    }
  }

  ExperimentConfig configFor(const std::string& kind) const {
    ExperimentConfig cfg = cfg_;
    cfg.estimator.kind = kind;
    return cfg;
  }

  ilc::SensorSample sample(std::int32_t trial, std::uint32_t t, std::uint32_t attempt = 1) const {
    ilc::SensorSample s;
    s.plant_id(kPlant);
    s.trial(trial);
    s.attempt(attempt);
    s.index(t);
    s.stamp_ns(1000ull * t);
    s.theta_m(theta_m_[t]);
    s.arm_acc(arm_acc_[t]);
    s.theta_a_encoder(theta_a_[t]);
    return s;
  }

  ilc::PlantTrial record(std::int32_t trial, std::uint32_t attempt = 1) const {
    ilc::PlantTrial p;
    p.plant_id(kPlant);
    p.trial(trial);
    p.attempt(attempt);
    p.outcome(ilc::TRIAL_COMPLETED);
    p.theta_m(theta_m_);
    p.arm_acc(arm_acc_);
    p.theta_a_encoder(theta_a_);
    p.u(std::vector<double>(n_, 0.0));
    return p;
  }

  ilc::TrialControl control(std::int32_t trial, ilc::TrialCommandKind kind,
                            std::uint32_t attempt = 1) const {
    return protocol::trialControl(kPlant, protocol::AttemptId{trial, attempt}, kind, n_);
  }

  // The reference: a freshly made estimator of `kind` over the whole record.
  std::vector<double> directRun(const std::string& kind) const {
    const ExperimentConfig cfg = configFor(kind);
    const auto e = makeArmAngleEstimator(kind, estimatorParams(cfg));
    std::vector<double> out;
    for (std::size_t t = 0; t < theta_m_.size(); ++t)
      out.push_back(e->step(ArmSensorReading{theta_m_[t], arm_acc_[t], theta_a_[t]}));
    return out;
  }

  // What was ignored left trial `trial` untouched: it is the ready trial with `received`
  // samples, its next sample is still estimated and its record still answered.
  void expectTrialGoesOn(EstimatorCore& core, std::int32_t trial, std::uint32_t received) const {
    EXPECT_EQ(core.readyTrial(), trial);
    EXPECT_EQ(core.receivedCount(), received);
    EXPECT_TRUE(core.onSensor(sample(trial, received)));
    EXPECT_TRUE(core.onPlantTrial(record(trial)));
  }

  void expectRejected(const EstimatorCore& core, const std::string& field) const {
    EXPECT_EQ(core.lastDisposition(), Disposition::kRejected);
    EXPECT_EQ(core.lastRejection().field, field) << core.lastRejection().why;
  }

  ExperimentConfig cfg_;
  std::uint32_t n_;
  std::vector<double> theta_m_, arm_acc_, theta_a_;
};

// Nothing lost: the live estimates, the recomputed EstimateTrial and a direct run of a fresh
// estimator are the same numbers (same code, same inputs, same initial state: EXPECT_EQ).
TEST_F(EstimatorCoreTest, LiveEstimatesEqualTheRecomputedTrialWhenNothingIsLost) {
  for (const std::string kind : {"accelerometer", "kalman", "model", "encoder"}) {
    SCOPED_TRACE(kind);
    EstimatorCore core(configFor(kind), kPlant);
    ASSERT_EQ(core.onControl(control(0, ilc::TRIAL_RESET)), Disposition::kUsed);
    std::vector<double> live;
    for (std::uint32_t t = 0; t <= n_; ++t) {
      const std::optional<ilc::ArmAngleEstimate> e = core.onSensor(sample(0, t));
      ASSERT_TRUE(e) << "t = " << t << ": " << core.lastRejection().why;
      EXPECT_EQ(e->plant_id(), kPlant);
      EXPECT_EQ(e->trial(), 0);
      EXPECT_EQ(e->attempt(), 1u);
      EXPECT_EQ(e->index(), t);
      live.push_back(e->theta_a_hat());
    }
    const std::optional<ilc::EstimateTrial> out = core.onPlantTrial(record(0));
    ASSERT_TRUE(out) << core.lastRejection().field << ": " << core.lastRejection().why;
    EXPECT_EQ(out->plant_id(), kPlant);
    EXPECT_EQ(out->trial(), 0);
    EXPECT_EQ(out->attempt(), 1u);
    EXPECT_EQ(out->estimator().to_string(), kind);
    EXPECT_TRUE(out->missing().empty());
    ASSERT_EQ(out->theta_a_hat().size(), n_ + 1);
    const std::vector<double> direct = directRun(kind);
    for (std::uint32_t t = 0; t <= n_; ++t) {
      EXPECT_EQ(out->theta_a_hat()[t], live[t]) << "t = " << t;
      EXPECT_EQ(out->theta_a_hat()[t], direct[t]) << "t = " << t;
    }
  }
}

// Samples 0, 10, 11 and N lost on the way: they are listed in `missing`, and the EstimateTrial
// is still complete and equal to a full recomputation (the Kalman estimator has state, so
// the live estimates after the gap differ from it; the record does not).
TEST_F(EstimatorCoreTest, AGapIsListedInMissingAndTheTrialIsStillComplete) {
  EstimatorCore core(configFor("kalman"), kPlant);
  const std::set<std::uint32_t> lost = {0, 10, 11, n_};
  std::vector<double> live(n_ + 1, std::numeric_limits<double>::quiet_NaN());
  for (std::uint32_t t = 0; t <= n_; ++t) {
    if (lost.count(t)) continue;
    const std::optional<ilc::ArmAngleEstimate> e = core.onSensor(sample(0, t));
    ASSERT_TRUE(e) << "t = " << t;
    live[t] = e->theta_a_hat();
  }
  EXPECT_EQ(core.receivedCount(), n_ + 1 - lost.size());
  const std::optional<ilc::EstimateTrial> out = core.onPlantTrial(record(0));
  ASSERT_TRUE(out);
  EXPECT_EQ(out->missing(), (std::vector<std::uint32_t>{0, 10, 11, n_}));
  ASSERT_EQ(out->theta_a_hat().size(), n_ + 1);
  const std::vector<double> direct = directRun("kalman");
  for (std::uint32_t t = 0; t <= n_; ++t) EXPECT_EQ(out->theta_a_hat()[t], direct[t]) << t;
  std::size_t differ = 0;
  for (std::uint32_t t = 1; t < n_; ++t) differ += !lost.count(t) && live[t] != direct[t];
  EXPECT_GT(differ, 0u) << "the live run lost state; the recomputation must not depend on it";
}

// Every record is recomputed from rest: the second trial's EstimateTrial equals a fresh run
// too, although the estimator that computed the first one ended in a moving state.
TEST_F(EstimatorCoreTest, EachRecordIsRecomputedFromRest) {
  EstimatorCore core(configFor("model"), kPlant);
  const std::vector<double> direct = directRun("model");
  for (const std::int32_t k : {0, 1}) {
    ASSERT_EQ(core.onControl(control(k, ilc::TRIAL_RESET)), Disposition::kUsed);
    const std::optional<ilc::EstimateTrial> out = core.onPlantTrial(record(k));
    ASSERT_TRUE(out);
    EXPECT_EQ(out->missing().size(), n_ + 1) << "no sample was received live";
    for (std::uint32_t t = 0; t <= n_; ++t) EXPECT_EQ(out->theta_a_hat()[t], direct[t]) << t;
  }
}

TEST_F(EstimatorCoreTest, RejectsMalformedPlantTrialVectorsNamingTheField) {
  EstimatorCore core(cfg_, kPlant);
  ASSERT_EQ(core.onControl(control(0, ilc::TRIAL_RESET)), Disposition::kUsed);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    std::string field;
    std::function<void(ilc::PlantTrial&)> spoil;
  };
  const std::vector<Case> cases = {
      {"attempt", [&](ilc::PlantTrial& p) { p.attempt(0); }},
      {"theta_m.size", [&](ilc::PlantTrial& p) { p.theta_m().pop_back(); }},
      {"arm_acc.size", [&](ilc::PlantTrial& p) { p.arm_acc().push_back(0.0); }},
      {"theta_a_encoder.size", [&](ilc::PlantTrial& p) { p.theta_a_encoder().clear(); }},
      {"theta_m[0]", [&](ilc::PlantTrial& p) { p.theta_m()[0] = nan; }},
      {"arm_acc[17]", [&](ilc::PlantTrial& p) { p.arm_acc()[17] = -inf; }},
      {"theta_a_encoder[" + std::to_string(n_) + "]",
       [&](ilc::PlantTrial& p) { p.theta_a_encoder()[n_] = inf; }},
  };
  for (const Case& c : cases) {
    ilc::PlantTrial p = record(0);
    c.spoil(p);
    EXPECT_FALSE(core.onPlantTrial(p));
    expectRejected(core, c.field);
  }
  EXPECT_EQ(core.lastRejection().value, "inf");
  ilc::PlantTrial short_m = record(0);
  short_m.theta_m().pop_back();
  EXPECT_FALSE(core.onPlantTrial(short_m));
  EXPECT_EQ(core.lastRejection().text(), "theta_m.size = " + std::to_string(n_) +
                                             ": expected N + 1 = " + std::to_string(n_ + 1));
  ilc::PlantTrial no_attempt = record(0);
  no_attempt.attempt(0);
  EXPECT_FALSE(core.onPlantTrial(no_attempt));
  EXPECT_EQ(core.lastRejection().text(), "attempt = 0: attempts start at 1");
  // A good record is still answered after the rejections.
  EXPECT_TRUE(core.onPlantTrial(record(0)));
}

// A record is answered for the attempt followed only: the record of a trial or attempt never
// followed (neither its control nor its samples came here) is ignored, as is another plant's;
// an aborted record gives nothing; a second copy of the answered record is rejected, also
// after a late RESET of that attempt; once attempt 2 is followed (the trial is repeated), its
// record is answered, and attempt 1's is stale.
TEST_F(EstimatorCoreTest, RecordsOfOtherTrialsAbortedOrRepeatedGiveNoEstimate) {
  EstimatorCore core(cfg_, kPlant);
  EXPECT_FALSE(core.onPlantTrial(record(0)));
  EXPECT_EQ(core.lastDisposition(), Disposition::kIgnored) << "nothing followed yet";
  ASSERT_EQ(core.onControl(control(0, ilc::TRIAL_RESET)), Disposition::kUsed);
  EXPECT_FALSE(core.onPlantTrial(record(1)));
  EXPECT_EQ(core.lastDisposition(), Disposition::kIgnored);
  ilc::PlantTrial other = record(0);
  other.plant_id(kPlant + 1);
  EXPECT_FALSE(core.onPlantTrial(other));
  EXPECT_EQ(core.lastDisposition(), Disposition::kIgnored);
  ilc::PlantTrial aborted = record(0);
  aborted.outcome(ilc::TRIAL_ABORTED);
  aborted.theta_m().resize(12);  // an aborted record is as long as it got
  EXPECT_FALSE(core.onPlantTrial(aborted));
  EXPECT_EQ(core.lastDisposition(), Disposition::kUsed);
  ASSERT_TRUE(core.onPlantTrial(record(0)));
  EXPECT_FALSE(core.onPlantTrial(record(0)));
  expectRejected(core, "trial");
  EXPECT_EQ(core.lastRejection().why, "trial 0 attempt 1: its EstimateTrial was published already");
  ASSERT_EQ(core.onControl(control(0, ilc::TRIAL_RESET)), Disposition::kUsed);
  EXPECT_FALSE(core.onPlantTrial(record(0))) << "a late RESET does not begin the attempt again";
  expectRejected(core, "trial");
  // RESET (0, 2): the trial is repeated; its record is answered with its attempt.
  ASSERT_EQ(core.onControl(control(0, ilc::TRIAL_RESET, 2)), Disposition::kUsed);
  const std::optional<ilc::EstimateTrial> repeat = core.onPlantTrial(record(0, 2));
  ASSERT_TRUE(repeat) << core.lastRejection().text();
  EXPECT_EQ(repeat->attempt(), 2u);
  EXPECT_FALSE(core.onPlantTrial(record(0, 1)));
  EXPECT_EQ(core.lastDisposition(), Disposition::kIgnored);
}

TEST_F(EstimatorCoreTest, RejectsMalformedLiveSamples) {
  EstimatorCore core(cfg_, kPlant);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  ilc::SensorSample s = sample(0, 0);
  s.theta_m(nan);
  EXPECT_FALSE(core.onSensor(s));
  expectRejected(core, "theta_m");
  s = sample(0, 0);
  s.arm_acc(std::numeric_limits<double>::infinity());
  EXPECT_FALSE(core.onSensor(s));
  expectRejected(core, "arm_acc");
  s = sample(0, 0);
  s.theta_a_encoder(nan);
  EXPECT_FALSE(core.onSensor(s));
  expectRejected(core, "theta_a_encoder");

  ASSERT_TRUE(core.onSensor(sample(0, 0)));
  ASSERT_TRUE(core.onSensor(sample(0, 1)));
  ilc::SensorSample duplicate = sample(0, 1);
  duplicate.stamp_ns(duplicate.stamp_ns() + 1);  // index 1 again, not the sample used
  EXPECT_FALSE(core.onSensor(duplicate));
  expectRejected(core, "index");
  EXPECT_EQ(core.lastRejection().why.rfind("duplicate", 0), 0u) << core.lastRejection().why;
  // The sample used last, again (a lockstep plant publishes it again when no command came):
  // no second estimate, and not an error.
  EXPECT_FALSE(core.onSensor(sample(0, 1)));
  EXPECT_EQ(core.lastDisposition(), Disposition::kIgnored);
  const std::uint64_t ignored = core.ignoredCount();
  ASSERT_TRUE(core.onSensor(sample(0, 4)));
  EXPECT_FALSE(core.onSensor(sample(0, 3)));
  expectRejected(core, "index");
  EXPECT_EQ(core.lastRejection().why.rfind("out of order", 0), 0u) << core.lastRejection().why;
  ilc::SensorSample beyond = sample(0, 5);
  beyond.index(n_ + 1);
  EXPECT_FALSE(core.onSensor(beyond));
  expectRejected(core, "index");
  EXPECT_FALSE(core.onSensor(sample(2, 5)));
  expectRejected(core, "trial");
  EXPECT_EQ(core.lastRejection().why, "more than one trial ahead of trial 0 attempt 1");
  EXPECT_EQ(core.follower().count(protocol::Follow::kAhead), 1u);
  ilc::SensorSample no_attempt = sample(0, 5);
  no_attempt.attempt(0);
  EXPECT_FALSE(core.onSensor(no_attempt));
  EXPECT_EQ(core.lastRejection().text(), "attempt = 0: attempts start at 1");
  EXPECT_EQ(core.receivedCount(), 3u);

  ilc::SensorSample other = sample(0, 6);
  other.plant_id(kPlant + 1);
  EXPECT_FALSE(core.onSensor(other));
  EXPECT_EQ(core.lastDisposition(), Disposition::kIgnored);
  EXPECT_EQ(core.ignoredCount(), ignored + 1);
}

TEST_F(EstimatorCoreTest, RejectsMalformedTrialControl) {
  EstimatorCore core(cfg_, kPlant);
  ilc::TrialControl c = control(1, ilc::TRIAL_RESET);
  c.samples(n_ - 1);
  EXPECT_EQ(core.onControl(c), Disposition::kRejected);
  expectRejected(core, "samples");
  for (const ilc::TrialCommandKind kind : {ilc::TRIAL_RESET, ilc::TRIAL_START}) {
    EXPECT_EQ(core.onControl(control(1, kind, 0)), Disposition::kRejected);
    EXPECT_EQ(core.lastRejection().text(), "attempt = 0: attempts start at 1");
  }
  EXPECT_EQ(core.readyTrial(), 0);
  EXPECT_EQ(core.currentAttempt(), 0u);
  EXPECT_EQ(core.onControl(control(1, ilc::EXPERIMENT_DONE, 0)), Disposition::kUsed)
      << "EXPERIMENT_DONE is not of an attempt: 0 is well formed";
}

// The identification trial (kIdentificationTrial = -1, with its own sample count) runs on the
// plant before the learning trials; a late joiner also receives its PlantTrial from the
// transient-local history. None of it is the estimator's: ignored without a rejection, no
// estimate, and the state for trial 0 is untouched.
TEST_F(EstimatorCoreTest, IgnoresTheIdentificationTrialQuietly) {
  EstimatorCore core(cfg_, kPlant);
  ilc::TrialControl c = control(kIdentificationTrial, ilc::TRIAL_RESET);
  c.samples(6250);
  EXPECT_EQ(core.onControl(c), Disposition::kIgnored);
  ilc::SensorSample s = sample(0, 0);
  s.trial(kIdentificationTrial);
  EXPECT_FALSE(core.onSensor(s));
  EXPECT_EQ(core.lastDisposition(), Disposition::kIgnored);
  s.index(6000);
  EXPECT_FALSE(core.onSensor(s));
  EXPECT_EQ(core.lastDisposition(), Disposition::kIgnored);
  ilc::PlantTrial identification = record(0);
  identification.trial(kIdentificationTrial);
  identification.theta_m(std::vector<double>(6251, 0.0));
  EXPECT_FALSE(core.onPlantTrial(identification));
  EXPECT_EQ(core.lastDisposition(), Disposition::kIgnored);
  EXPECT_EQ(core.ignoredCount(), 4u);
  expectTrialGoesOn(core, 0, 0);
}

// Trials only move forward: RESET or START of an earlier trial is stale (ignored, counted)
// and does not reset the running trial's state (its live samples and its EstimateTrial go on
// as before).
TEST_F(EstimatorCoreTest, IgnoresControlForAnEarlierTrial) {
  EstimatorCore core(cfg_, kPlant);
  ASSERT_EQ(core.onControl(control(2, ilc::TRIAL_RESET)), Disposition::kUsed);
  ASSERT_TRUE(core.onSensor(sample(2, 0)));
  for (const ilc::TrialCommandKind kind : {ilc::TRIAL_RESET, ilc::TRIAL_START}) {
    EXPECT_EQ(core.onControl(control(1, kind)), Disposition::kIgnored);
  }
  EXPECT_EQ(core.follower().count(protocol::Follow::kStale), 2u);
  expectTrialGoesOn(core, 2, 1);
}

// The applied input is part of the record: a record whose u is not N finite values is
// malformed, and the real record of the trial is still answered afterwards.
TEST_F(EstimatorCoreTest, RejectsARecordWithABadInputSeries) {
  EstimatorCore core(cfg_, kPlant);
  ASSERT_EQ(core.onControl(control(0, ilc::TRIAL_RESET)), Disposition::kUsed);
  ilc::PlantTrial long_u = record(0);
  long_u.u().resize(n_ + 1);
  EXPECT_FALSE(core.onPlantTrial(long_u));
  expectRejected(core, "u.size");
  EXPECT_EQ(core.lastRejection().why, "expected N = " + std::to_string(n_));
  EXPECT_EQ(core.lastRejection().value, std::to_string(n_ + 1));
  ilc::PlantTrial nan_u = record(0);
  nan_u.u()[9] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(core.onPlantTrial(nan_u));
  expectRejected(core, "u[9]");
  EXPECT_TRUE(core.onPlantTrial(record(0)));
}

// ready_trial: 0 at start-up (trial 0 may start), k after RESET k, and k after the first
// sample of trial k = current + 1.
TEST_F(EstimatorCoreTest, ReadyTrialIsTheTrialResetFor) {
  EstimatorCore core(cfg_, kPlant);
  EXPECT_EQ(core.readyTrial(), 0);
  ASSERT_EQ(core.onControl(control(3, ilc::TRIAL_RESET)), Disposition::kUsed);
  EXPECT_EQ(core.readyTrial(), 3);
  ASSERT_TRUE(core.onSensor(sample(4, 0)));
  EXPECT_EQ(core.readyTrial(), 4);
  ASSERT_EQ(core.onControl(control(4, ilc::EXPERIMENT_DONE)), Disposition::kUsed);
  EXPECT_TRUE(core.experimentDone());
}

// The Kalman estimator carries state across samples; after most of trial 0 the first samples
// of trial 1 must be estimated as by a fresh estimator (reset at t = 0, with or without RESET).
TEST_F(EstimatorCoreTest, ANewTrialResetsTheLiveEstimator) {
  const std::vector<double> direct = directRun("kalman");
  for (const bool with_reset : {false, true}) {
    EstimatorCore core(configFor("kalman"), kPlant);
    for (std::uint32_t t = 0; t < 200; ++t) ASSERT_TRUE(core.onSensor(sample(0, t)));
    if (with_reset) {
      ASSERT_EQ(core.onControl(control(1, ilc::TRIAL_RESET)), Disposition::kUsed);
    }
    for (std::uint32_t t = 0; t < 5; ++t) {
      const std::optional<ilc::ArmAngleEstimate> e = core.onSensor(sample(1, t));
      ASSERT_TRUE(e);
      EXPECT_EQ(e->theta_a_hat(), direct[t]) << "t = " << t;
    }
    EXPECT_EQ(core.receivedCount(), 5u);
  }
}

// The first sample of attempt 2 comes before the RESET and START of attempt 2 (different
// topics), while attempt 1 runs, after it was aborted, or after it ended: the estimator begins
// attempt 2 at that sample (a fresh Kalman estimator), and the late RESET and START change
// nothing. Every estimate equals, bit for bit, the undisturbed run of a fresh estimator over
// the samples, and carries attempt 2; so does the EstimateTrial.
TEST_F(EstimatorCoreTest, ARepeatsSampleBeforeItsResetBeginsTheRepeat) {
  const std::vector<double> direct = directRun("kalman");
  enum class Before { kRunning, kAborted, kEnded };
  for (const Before before : {Before::kRunning, Before::kAborted, Before::kEnded}) {
    SCOPED_TRACE(static_cast<int>(before));
    EstimatorCore core(configFor("kalman"), kPlant);
    ASSERT_EQ(core.onControl(control(0, ilc::TRIAL_RESET, 1)), Disposition::kUsed);
    ASSERT_EQ(core.onControl(control(0, ilc::TRIAL_START, 1)), Disposition::kUsed);
    const std::uint32_t run = before == Before::kEnded ? n_ + 1 : 200;
    for (std::uint32_t t = 0; t < run; ++t) ASSERT_TRUE(core.onSensor(sample(0, t, 1)));
    if (before == Before::kAborted) {
      ASSERT_EQ(core.onControl(control(0, ilc::TRIAL_ABORT, 1)), Disposition::kUsed);
    }
    if (before == Before::kEnded) {
      const std::optional<ilc::EstimateTrial> first = core.onPlantTrial(record(0, 1));
      ASSERT_TRUE(first);
      EXPECT_EQ(first->attempt(), 1u);
    }
    for (std::uint32_t t = 0; t <= n_; ++t) {
      if (t == 1) {
        EXPECT_EQ(core.onControl(control(0, ilc::TRIAL_RESET, 2)), Disposition::kUsed);
      }
      if (t == 3) {
        EXPECT_EQ(core.onControl(control(0, ilc::TRIAL_START, 2)), Disposition::kUsed);
      }
      const std::optional<ilc::ArmAngleEstimate> e = core.onSensor(sample(0, t, 2));
      ASSERT_TRUE(e) << "t = " << t << ": " << core.lastRejection().text();
      EXPECT_EQ(e->trial(), 0);
      EXPECT_EQ(e->attempt(), 2u);
      EXPECT_EQ(e->index(), t);
      EXPECT_EQ(e->theta_a_hat(), direct[t]) << "t = " << t;
    }
    EXPECT_EQ(core.currentAttempt(), 2u);
    EXPECT_EQ(core.receivedCount(), n_ + 1);
    if (before == Before::kAborted) {
      ilc::PlantTrial aborted = record(0, 1);  // attempt 1's record, late: stale
      aborted.outcome(ilc::TRIAL_ABORTED);
      aborted.theta_m().resize(200);
      EXPECT_FALSE(core.onPlantTrial(aborted));
      EXPECT_EQ(core.lastDisposition(), Disposition::kIgnored);
    }
    const std::optional<ilc::EstimateTrial> out = core.onPlantTrial(record(0, 2));
    ASSERT_TRUE(out) << core.lastRejection().text();
    EXPECT_EQ(out->attempt(), 2u);
    EXPECT_TRUE(out->missing().empty());
    EXPECT_EQ(out->theta_a_hat(), direct);
    // Attempt 1 is over for good: its samples are stale now.
    EXPECT_FALSE(core.onSensor(sample(0, 5, 1)));
    EXPECT_EQ(core.lastDisposition(), Disposition::kIgnored);
  }
}

// Attempt 1 aborted (its aborted record gives nothing), then attempt 2 from its RESET: the
// EstimateTrial of attempt 2 is complete, carries attempt 2 and is the recomputation of its
// record from rest.
TEST_F(EstimatorCoreTest, EstimateTrialOfTheRepeatAfterAnAbortedAttempt) {
  EstimatorCore core(configFor("model"), kPlant);
  ASSERT_EQ(core.onControl(control(0, ilc::TRIAL_RESET)), Disposition::kUsed);
  for (std::uint32_t t = 0; t < 100; ++t) ASSERT_TRUE(core.onSensor(sample(0, t)));
  ASSERT_EQ(core.onControl(control(0, ilc::TRIAL_ABORT)), Disposition::kUsed);
  ilc::PlantTrial aborted = record(0);
  aborted.outcome(ilc::TRIAL_ABORTED);
  aborted.theta_m().resize(100);
  aborted.arm_acc().resize(100);
  aborted.theta_a_encoder().resize(100);
  aborted.u().resize(99);
  EXPECT_FALSE(core.onPlantTrial(aborted));
  EXPECT_EQ(core.lastDisposition(), Disposition::kUsed);
  ASSERT_EQ(core.onControl(control(0, ilc::TRIAL_RESET, 2)), Disposition::kUsed);
  EXPECT_EQ(core.receivedCount(), 0u);
  ASSERT_EQ(core.onControl(control(0, ilc::TRIAL_START, 2)), Disposition::kUsed);
  for (std::uint32_t t = 0; t <= n_; ++t) {
    const std::optional<ilc::ArmAngleEstimate> e = core.onSensor(sample(0, t, 2));
    ASSERT_TRUE(e) << "t = " << t;
    EXPECT_EQ(e->attempt(), 2u);
  }
  const std::optional<ilc::EstimateTrial> out = core.onPlantTrial(record(0, 2));
  ASSERT_TRUE(out) << core.lastRejection().text();
  EXPECT_EQ(out->trial(), 0);
  EXPECT_EQ(out->attempt(), 2u);
  EXPECT_TRUE(out->missing().empty());
  EXPECT_EQ(out->theta_a_hat(), directRun("model"));
}

// RESET and START of the attempt followed, taken after its first samples (another topic), or
// sent again: nothing changes, the live estimator keeps its state.
TEST_F(EstimatorCoreTest, ALateResetOfTheAttemptFollowedChangesNothing) {
  const std::vector<double> direct = directRun("kalman");
  EstimatorCore core(configFor("kalman"), kPlant);
  for (std::uint32_t t = 0; t < 50; ++t) ASSERT_TRUE(core.onSensor(sample(0, t)));
  for (const ilc::TrialCommandKind kind : {ilc::TRIAL_RESET, ilc::TRIAL_START, ilc::TRIAL_RESET}) {
    EXPECT_EQ(core.onControl(control(0, kind)), Disposition::kUsed);
    EXPECT_EQ(core.receivedCount(), 50u);
  }
  for (std::uint32_t t = 50; t < 60; ++t) {
    const std::optional<ilc::ArmAngleEstimate> e = core.onSensor(sample(0, t));
    ASSERT_TRUE(e);
    EXPECT_EQ(e->theta_a_hat(), direct[t]) << "t = " << t << ": the estimator was not reset";
  }
}

// History replayed after a restart, while attempt 2 of trial 1 is followed: controls, samples
// and records of earlier attempts are stale, ignored and counted, not rejected; the attempt
// followed goes on as if they had not come.
TEST_F(EstimatorCoreTest, ControlsSamplesAndRecordsOfAnEarlierAttemptAreStale) {
  const std::vector<double> direct = directRun("kalman");
  EstimatorCore core(configFor("kalman"), kPlant);
  ASSERT_EQ(core.onControl(control(1, ilc::TRIAL_RESET, 2)), Disposition::kUsed);
  for (std::uint32_t t = 0; t < 10; ++t) ASSERT_TRUE(core.onSensor(sample(1, t, 2)));
  const std::uint64_t ignored = core.ignoredCount();
  const std::uint64_t stale = core.follower().count(protocol::Follow::kStale);
  for (const ilc::TrialControl& c : {control(0, ilc::TRIAL_RESET), control(0, ilc::TRIAL_START),
                                     control(1, ilc::TRIAL_RESET), control(1, ilc::TRIAL_START)}) {
    EXPECT_EQ(core.onControl(c), Disposition::kIgnored) << c.trial() << " " << c.attempt();
  }
  for (const ilc::SensorSample& s : {sample(1, 10), sample(1, 3), sample(0, 200)}) {
    EXPECT_FALSE(core.onSensor(s));
    EXPECT_EQ(core.lastDisposition(), Disposition::kIgnored) << core.lastRejection().text();
  }
  for (const ilc::PlantTrial& r : {record(1, 1), record(0, 1)}) {
    EXPECT_FALSE(core.onPlantTrial(r));
    EXPECT_EQ(core.lastDisposition(), Disposition::kIgnored) << core.lastRejection().text();
  }
  EXPECT_EQ(core.follower().count(protocol::Follow::kStale), stale + 9);
  EXPECT_EQ(core.ignoredCount(), ignored + 9);
  EXPECT_EQ(core.readyTrial(), 1);
  EXPECT_EQ(core.currentAttempt(), 2u);
  EXPECT_EQ(core.receivedCount(), 10u);
  const std::optional<ilc::ArmAngleEstimate> e = core.onSensor(sample(1, 10, 2));
  ASSERT_TRUE(e);
  EXPECT_EQ(e->theta_a_hat(), direct[10]);
}

// Attempt numbers may jump (1 -> 3): attempt 3 is followed from its first sample or its RESET,
// attempt 2 is stale afterwards.
TEST_F(EstimatorCoreTest, FollowsAnAttemptNumberThatJumps) {
  const std::vector<double> direct = directRun("kalman");
  for (const bool by_reset : {true, false}) {
    SCOPED_TRACE(by_reset ? "by RESET" : "by its first sample");
    EstimatorCore core(configFor("kalman"), kPlant);
    for (std::uint32_t t = 0; t < 30; ++t) ASSERT_TRUE(core.onSensor(sample(0, t)));
    if (by_reset) {
      ASSERT_EQ(core.onControl(control(0, ilc::TRIAL_RESET, 3)), Disposition::kUsed);
      EXPECT_EQ(core.receivedCount(), 0u);
    }
    const std::optional<ilc::ArmAngleEstimate> e = core.onSensor(sample(0, 0, 3));
    ASSERT_TRUE(e);
    EXPECT_EQ(e->attempt(), 3u);
    EXPECT_EQ(e->theta_a_hat(), direct[0]);
    EXPECT_EQ(core.currentAttempt(), 3u);
    EXPECT_FALSE(core.onSensor(sample(0, 1, 2)));
    EXPECT_EQ(core.lastDisposition(), Disposition::kIgnored);
    EXPECT_EQ(core.onControl(control(0, ilc::TRIAL_RESET, 2)), Disposition::kIgnored);
    EXPECT_EQ(core.receivedCount(), 1u);
  }
}

// A newer attempt seen first at sample 5 (0 .. 4 lost): the estimator begins it there from
// rest, as a fresh estimator given sample 5 first, and its EstimateTrial lists 0 .. 4 missing.
TEST_F(EstimatorCoreTest, ANewerAttemptBeginsAtItsFirstSampleReceived) {
  EstimatorCore core(configFor("kalman"), kPlant);
  for (std::uint32_t t = 0; t < 100; ++t) ASSERT_TRUE(core.onSensor(sample(0, t)));
  const auto fresh = makeArmAngleEstimator("kalman", estimatorParams(configFor("kalman")));
  for (std::uint32_t t = 5; t <= n_; ++t) {
    const std::optional<ilc::ArmAngleEstimate> e = core.onSensor(sample(0, t, 2));
    ASSERT_TRUE(e) << "t = " << t;
    EXPECT_EQ(e->attempt(), 2u);
    EXPECT_EQ(e->theta_a_hat(),
              fresh->step(ArmSensorReading{theta_m_[t], arm_acc_[t], theta_a_[t]}))
        << "t = " << t;
  }
  const std::optional<ilc::EstimateTrial> out = core.onPlantTrial(record(0, 2));
  ASSERT_TRUE(out);
  EXPECT_EQ(out->missing(), (std::vector<std::uint32_t>{0, 1, 2, 3, 4}));
}

// Records of an attempt other than the one followed give nothing and are not errors: of an
// earlier attempt (stale), of a later attempt or the next trial that was never followed here
// (newer), or of a trial far ahead; the record of the attempt followed is answered with its
// attempt.
TEST_F(EstimatorCoreTest, RecordsOfAttemptsNotFollowedAreIgnored) {
  EstimatorCore core(cfg_, kPlant);
  ASSERT_EQ(core.onControl(control(1, ilc::TRIAL_RESET, 2)), Disposition::kUsed);
  const std::uint64_t newer = core.follower().count(protocol::Follow::kNewer);
  for (const ilc::PlantTrial& r : {record(1, 1), record(1, 3), record(2, 1), record(7, 1)}) {
    EXPECT_FALSE(core.onPlantTrial(r));
    EXPECT_EQ(core.lastDisposition(), Disposition::kIgnored)
        << r.trial() << " " << r.attempt() << ": " << core.lastRejection().text();
  }
  EXPECT_EQ(core.follower().count(protocol::Follow::kStale), 1u);
  EXPECT_EQ(core.follower().count(protocol::Follow::kNewer), newer + 2);
  EXPECT_EQ(core.follower().count(protocol::Follow::kAhead), 1u);
  EXPECT_EQ(core.currentAttempt(), 2u) << "a record moves nothing on";
  EXPECT_EQ(core.readyTrial(), 1);
  const std::optional<ilc::EstimateTrial> out = core.onPlantTrial(record(1, 2));
  ASSERT_TRUE(out) << core.lastRejection().text();
  EXPECT_EQ(out->trial(), 1);
  EXPECT_EQ(out->attempt(), 2u);
}

}  // namespace
}  // namespace flexarm::estimator
