#include "node/command_log.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

namespace flexarm::node {
namespace {

ilc::ActuatorCommand command(std::uint32_t plant, std::int32_t trial, std::uint32_t t,
                             std::uint64_t stamp, double u_fb, double u_ilc,
                             std::uint32_t attempt = 1) {
  ilc::ActuatorCommand c;
  c.plant_id(plant);
  c.trial(trial);
  c.attempt(attempt);
  c.index(t);
  c.sensor_stamp_ns(stamp);
  c.u_fb(u_fb);
  c.u_ilc(u_ilc);
  c.u(u_fb + u_ilc);
  return c;
}

TEST(CommandLog, RecordHoldsEveryCommandAtItsIndexAndZerosWhereNoneCame) {
  CommandLog log(3, 4);
  log.add(command(3, 7, 0, 100, 0.5, 0.25));
  log.add(command(3, 7, 1, 200, -1.0, 0.5));
  log.add(command(3, 7, 3, 400, 2.0, -0.5));  // index 2 never answered
  EXPECT_EQ(log.logged(), 3u);
  const std::optional<ilc::CommandTrial> r = log.take(7, 1);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->plant_id(), 3u);
  EXPECT_EQ(r->trial(), 7);
  EXPECT_EQ(r->sensor_stamp_ns(), (std::vector<std::uint64_t>{100, 200, 0, 400}));
  EXPECT_EQ(r->u_fb(), (std::vector<double>{0.5, -1.0, 0.0, 2.0}));
  EXPECT_EQ(r->u_ilc(), (std::vector<double>{0.25, 0.5, 0.0, -0.5}));
  EXPECT_EQ(r->u(), (std::vector<double>{0.75, -0.5, 0.0, 1.5}));
  // Taken: the log is empty again.
  EXPECT_EQ(log.logged(), 0u);
  EXPECT_FALSE(log.take(7, 1).has_value());
}

TEST(CommandLog, IgnoresOtherPlantsStaleTimeoutCommandsAndIndicesBeyondN) {
  CommandLog log(0, 3);
  log.add(command(1, 0, 0, 100, 1.0, 0.0));  // another plant
  log.add(command(0, 0, 1, 0, 0.0, 0.0));    // answers no sample (stale timeout)
  log.add(command(0, 0, 3, 300, 1.0, 0.0));  // t = N has no command
  EXPECT_EQ(log.logged(), 0u);
  EXPECT_FALSE(log.take(0, 1).has_value());
}

TEST(CommandLog, ANewTrialStartsANewLogAndARepeatedIndexReplaces) {
  CommandLog log(0, 2);
  log.add(command(0, 4, 0, 100, 1.0, 0.0));
  log.add(command(0, 4, 1, 200, 1.0, 0.0));
  log.add(command(0, 5, 0, 300, 2.0, 0.0));  // trial 4 was never taken: dropped
  log.add(command(0, 5, 0, 300, 3.0, 0.0));  // answered again: the newer one is kept
  EXPECT_EQ(log.logged(), 1u);
  EXPECT_FALSE(log.take(4, 1).has_value());
  const std::optional<ilc::CommandTrial> r = log.take(5, 1);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->sensor_stamp_ns(), (std::vector<std::uint64_t>{300, 0}));
  EXPECT_EQ(r->u(), (std::vector<double>{3.0, 0.0}));
}

TEST(CommandLog, ANewAttemptStartsANewLogWhateverTheStamps) {
  CommandLog log(0, 3);
  log.add(command(0, -1, 0, 100, 1.0, 0.0));
  log.add(command(0, -1, 1, 200, 1.0, 0.0));
  log.add(command(0, -1, 2, 300, 1.0, 0.0));
  log.add(command(0, -1, 0, 100, 1.0, 0.0));  // sample 0 answered again: same attempt
  EXPECT_EQ(log.logged(), 3u);
  // Attempt 2, stamped earlier than attempt 1's samples (the number decides, not the clock).
  log.add(command(0, -1, 0, 50, 2.0, 0.0, 2));
  log.add(command(0, -1, 1, 60, 2.0, 0.0, 2));  // (aborted before its index 2)
  EXPECT_FALSE(log.take(-1, 1).has_value());
  const std::optional<ilc::CommandTrial> r = log.take(-1, 2);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->attempt(), 2u);
  EXPECT_EQ(r->sensor_stamp_ns(), (std::vector<std::uint64_t>{50, 60, 0}));
}

TEST(CommandLog, RejectsSampleCountsOutsideTheIdlBound) {
  EXPECT_THROW(CommandLog(0, 0), std::invalid_argument);
  EXPECT_THROW(CommandLog(0, ilc::kMaxTrialSamples), std::invalid_argument);
  EXPECT_NO_THROW(CommandLog(0, ilc::kMaxTrialSamples - 1));
}

}  // namespace
}  // namespace flexarm::node
