// recorder_checks: the run's trial bounds, statuses, the stale-timeout command and the order
// of the live streams.
#include "recorder/recorder_checks.hpp"

#include <gtest/gtest.h>

#include <string>

namespace flexarm::recorder {
namespace {

// K = 5, N = 10, N_id = 100.
constexpr TrialBounds kBounds{5, 10, 100};

TEST(RecorderChecksTest, TrialsAreBoundedByTheRun) {
  EXPECT_EQ(kBounds.samplesOf(-1), 100u);
  EXPECT_EQ(kBounds.samplesOf(3), 10u);
  for (const std::int32_t trial : {-1, 0, 5}) EXPECT_FALSE(checkTrial(kBounds, "t", trial)) << trial;
  for (const std::int32_t trial : {-2, 6, 1 << 30}) {
    const auto r = checkTrial(kBounds, "flexarm/sensor", trial);
    ASSERT_TRUE(r) << trial;
    EXPECT_EQ(r->topic, "flexarm/sensor");
    EXPECT_EQ(r->field, "trial");
    EXPECT_EQ(r->value, std::to_string(trial));
    EXPECT_NE(r->why.find("-1 .. K = 5"), std::string::npos) << r->why;
  }
  // Without a usable identification duration, trial -1 is refused (its N is unknown).
  const TrialBounds no_id{5, 10, 0};
  EXPECT_EQ(no_id.samplesOf(-1), 10u);
  const auto r = checkTrial(no_id, "t", -1, "iteration");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->field, "iteration");
  EXPECT_NE(r->why.find("identification"), std::string::npos) << r->why;
  // ... but an idle plant's state of trial -1 is not.
  EXPECT_FALSE(checkStateTrial(no_id, -1));
  EXPECT_TRUE(checkStateTrial(no_id, 6));
  // Attempts start at 1.
  EXPECT_FALSE(checkAttemptOf(kBounds, "t", 2, 1));
  const auto zero = checkAttemptOf(kBounds, "t", 2, 0);
  ASSERT_TRUE(zero);
  EXPECT_EQ(zero->field, "attempt");
  EXPECT_EQ(zero->value, "0");
  EXPECT_EQ(checkAttemptOf(kBounds, "t", 9, 0)->field, "trial") << "the trial first";
}

TEST(RecorderChecksTest, InputsStatusesAndStaleCommands) {
  EXPECT_FALSE(checkIteration(kBounds, 0));
  EXPECT_FALSE(checkIteration(kBounds, 6)) << "U(K+1)";
  EXPECT_EQ(checkIteration(kBounds, 7)->value, "7");
  EXPECT_EQ(checkIteration(kBounds, -1)->field, "iteration");
  ilc::ServiceStatus s;
  s.role(ilc::ROLE_LEARNER);
  s.ready_trial(6);
  EXPECT_FALSE(checkStatus(kBounds, s));
  s.ready_trial(7);
  EXPECT_EQ(checkStatus(kBounds, s)->field, "ready_trial");
  s.ready_trial(-1);
  s.role(static_cast<ilc::ServiceRole>(40));
  EXPECT_EQ(checkStatus(kBounds, s)->value, "40");
  ilc::ActuatorCommand c;
  EXPECT_EQ(checkAnswersASample(c)->field, "sensor_stamp_ns");
  c.sensor_stamp_ns(1);
  EXPECT_FALSE(checkAnswersASample(c));
}

TEST(RecorderChecksTest, LiveStreamsArePerPlantTopicAndAttempt) {
  LiveOrder live;
  protocol::Rejection why;
  using T = LiveOrder::Topic;
  using R = LiveOrder::Result;
  const protocol::AttemptId a1{2, 1}, a2{2, 2};
  EXPECT_EQ(live.next(0, T::kSensor, a1, 3, 77, {1, 2, 3}, why), R::kNext);
  EXPECT_EQ(live.next(0, T::kSensor, a1, 3, 77, {1, 2, 3}, why), R::kRepeat);
  EXPECT_EQ(live.next(0, T::kSensor, a1, 3, 78, {1, 2, 3}, why), R::kRejected);
  EXPECT_EQ(why.field, "index");
  EXPECT_EQ(why.value, "3");
  EXPECT_EQ(why.topic, "flexarm/sensor");
  EXPECT_NE(why.why.find("trial 2 attempt 1"), std::string::npos) << why.why;
  EXPECT_EQ(live.next(0, T::kSensor, a1, 2, 79, {1, 2, 3}, why), R::kRejected);
  // Other attempts, topics and plants are streams of their own.
  EXPECT_EQ(live.next(0, T::kSensor, a2, 0, 80, {1, 2, 3}, why), R::kNext);
  EXPECT_EQ(live.next(0, T::kCommand, a1, 0, 80, {1, 2, 3}, why), R::kNext);
  EXPECT_EQ(live.next(1, T::kSensor, a1, 0, 80, {1, 2, 3}, why), R::kNext);
  // Without a stamp (arm_estimate) the same index again is not told from a duplicate.
  EXPECT_EQ(live.next(0, T::kArmEstimate, a1, 4, 0, {1, 0, 0}, why), R::kNext);
  EXPECT_EQ(live.next(0, T::kArmEstimate, a1, 4, 0, {1, 0, 0}, why), R::kRejected);
  EXPECT_EQ(why.topic, "flexarm/arm_estimate");
  EXPECT_EQ(live.next(0, T::kSensor, a1, 9, 90, {1, 2, 3}, why), R::kNext);
  EXPECT_EQ(live.stored(0, T::kSensor, a1), 2u);
  EXPECT_EQ(live.stored(0, T::kSensor, a2), 1u);
  EXPECT_EQ(live.stored(0, T::kCommand, a2), 0u);
}

}  // namespace
}  // namespace flexarm::recorder
