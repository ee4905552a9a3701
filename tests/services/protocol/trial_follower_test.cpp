// TrialFollower and AttemptId (services/protocol/trial_follower): the class of a message
// (plant, trial, attempt) against the followed attempt, the counts and the summary.
#include "protocol/trial_follower.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <initializer_list>
#include <limits>

namespace flexarm::protocol {
namespace {

constexpr std::uint32_t kPlant = 2;
constexpr std::int32_t kMax = std::numeric_limits<std::int32_t>::max();
constexpr std::int32_t kMin = std::numeric_limits<std::int32_t>::min();

// A message (trial, attempt) from kPlant and what it is, for the failure message.
struct Message {
  std::int32_t trial;
  std::uint32_t attempt;
  const char* what;
};

// Every one of `messages` classifies as `want` against what `f` follows.
void expectEach(const TrialFollower& f, Follow want, std::initializer_list<Message> messages) {
  for (const Message& m : messages) {
    EXPECT_EQ(f.classify(kPlant, m.trial, m.attempt), want)
        << m.what << " (trial " << m.trial << ", attempt " << m.attempt << ")";
  }
}

TEST(AttemptId, OrdersByTrialThenAttempt) {
  const AttemptId a{3, 2};
  EXPECT_TRUE(a == (AttemptId{3, 2}));
  EXPECT_FALSE(a != (AttemptId{3, 2}));
  EXPECT_TRUE(a != (AttemptId{3, 1}));
  EXPECT_TRUE((AttemptId{3, 1}) < a);
  EXPECT_TRUE(a < (AttemptId{3, 3}));
  EXPECT_TRUE((AttemptId{2, 9}) < a) << "an earlier trial, whatever its attempt";
  EXPECT_TRUE(a < (AttemptId{4, 1}));
  EXPECT_TRUE((AttemptId{-1, 7}) < (AttemptId{0, 1})) << "identification before trial 0";
  EXPECT_TRUE((AttemptId{4, 1}) > a);
  EXPECT_FALSE(a > a);
  EXPECT_TRUE(a <= a);
  EXPECT_TRUE(a >= a);
  EXPECT_TRUE((AttemptId{3, 1}) <= a);
  EXPECT_FALSE((AttemptId{3, 3}) <= a);
  EXPECT_TRUE((AttemptId{3, 3}) >= a);
  EXPECT_FALSE((AttemptId{3, 1}) >= a);
  EXPECT_EQ(AttemptId{}, (AttemptId{0, 1})) << "default: trial 0, attempt 1";
}

TEST(AttemptId, ToString) {
  EXPECT_EQ(toString(AttemptId{3, 2}), "trial 3 attempt 2");
  EXPECT_EQ(toString(AttemptId{-1, 1}), "trial -1 attempt 1");
}

TEST(Follow, ToString) {
  EXPECT_STREQ(toString(Follow::kCurrent), "current");
  EXPECT_STREQ(toString(Follow::kNewer), "newer");
  EXPECT_STREQ(toString(Follow::kStale), "stale");
  EXPECT_STREQ(toString(Follow::kAhead), "ahead");
  EXPECT_STREQ(toString(Follow::kOtherPlant), "other plant");
  EXPECT_STREQ(toString(Follow::kInvalid), "invalid");
  EXPECT_STREQ(toString(static_cast<Follow>(17)), "?");
}

TEST(TrialFollower, BeforeAnythingIsFollowedEveryValidMessageIsNewer) {
  const TrialFollower f(kPlant, 1);
  EXPECT_FALSE(f.current().has_value());
  EXPECT_EQ(f.plantId(), kPlant);
  EXPECT_EQ(f.classify(kPlant, 0, 1), Follow::kNewer);
  EXPECT_EQ(f.classify(kPlant, -1, 1), Follow::kNewer);
  EXPECT_EQ(f.classify(kPlant, 7, 3), Follow::kNewer);
  // max_ahead is not applied: a service that starts late follows what it hears first.
  EXPECT_EQ(f.classify(kPlant, 1000, 1), Follow::kNewer);
  EXPECT_EQ(f.classify(kPlant, kMax, 1), Follow::kNewer);
  EXPECT_EQ(f.classify(kPlant, kMin, 1), Follow::kNewer);
  // ... but another plant and attempt 0 are what they are.
  EXPECT_EQ(f.classify(kPlant + 1, 0, 1), Follow::kOtherPlant);
  EXPECT_EQ(f.classify(kPlant, 0, 0), Follow::kInvalid);
}

TEST(TrialFollower, TheFollowedAttemptIsCurrentAsOftenAsItComes) {
  TrialFollower f(kPlant);
  f.follow({3, 2});
  ASSERT_TRUE(f.current().has_value());
  EXPECT_EQ(*f.current(), (AttemptId{3, 2}));
  EXPECT_EQ(f.classify(kPlant, 3, 2), Follow::kCurrent);
  EXPECT_EQ(f.observe(kPlant, 3, 2), Follow::kCurrent);
  EXPECT_EQ(f.observe(kPlant, 3, 2), Follow::kCurrent) << "the same attempt twice";
  EXPECT_EQ(f.count(Follow::kCurrent), 2u);
}

TEST(TrialFollower, ARepeatOrALaterTrialIsNewer) {
  TrialFollower f(kPlant, 1);
  f.follow({3, 1});
  expectEach(f, Follow::kNewer,
             {{3, 2, "same trial, next attempt"},
              {3, 4, "same trial, attempts missed"},
              {4, 1, "the next trial"},
              {4, 3, "the next trial, a later attempt"},
              {3, kMax, "attempt INT32_MAX"},
              {3, std::numeric_limits<std::uint32_t>::max(), "attempt UINT32_MAX"}});
}

TEST(TrialFollower, AnEarlierAttemptOrTrialIsStale) {
  TrialFollower f(kPlant, 1);
  f.follow({3, 2});
  expectEach(f, Follow::kStale,
             {{3, 1, "earlier attempt"},
              {2, 1, "earlier trial"},
              {2, 9, "earlier trial, higher attempt"},
              {kMin, 1, "trial INT32_MIN"}});
  // The identification trial -1 precedes trial 0.
  f.follow({0, 1});
  EXPECT_EQ(f.classify(kPlant, -1, 1), Follow::kStale);
  EXPECT_EQ(f.classify(kPlant, -1, 5), Follow::kStale);
  f.follow({-1, 2});
  EXPECT_EQ(f.classify(kPlant, -1, 1), Follow::kStale);
  EXPECT_EQ(f.classify(kPlant, -1, 2), Follow::kCurrent);
  EXPECT_EQ(f.classify(kPlant, -1, 3), Follow::kNewer);
  EXPECT_EQ(f.classify(kPlant, 0, 1), Follow::kNewer);
}

TEST(TrialFollower, ATrialBeyondMaxAheadIsAhead) {
  TrialFollower none(kPlant, 0);
  none.follow({3, 1});
  EXPECT_EQ(none.classify(kPlant, 3, 2), Follow::kNewer) << "a repeat is never ahead";
  EXPECT_EQ(none.classify(kPlant, 4, 1), Follow::kAhead);
  EXPECT_EQ(none.classify(kPlant, 2, 1), Follow::kStale);

  TrialFollower one(kPlant, 1);
  one.follow({3, 1});
  EXPECT_EQ(one.classify(kPlant, 4, 1), Follow::kNewer);
  EXPECT_EQ(one.classify(kPlant, 5, 1), Follow::kAhead);
  EXPECT_EQ(one.classify(kPlant, 1003, 1), Follow::kAhead);
  one.follow({-1, 1});  // identification: trial 0 is the next one
  EXPECT_EQ(one.classify(kPlant, 0, 1), Follow::kNewer);
  EXPECT_EQ(one.classify(kPlant, 1, 1), Follow::kAhead);

  TrialFollower unbounded(kPlant);
  unbounded.follow({3, 1});
  EXPECT_EQ(unbounded.classify(kPlant, 1003, 1), Follow::kNewer);
  EXPECT_EQ(unbounded.classify(kPlant, kMax, 1), Follow::kNewer);
  // From below 0 the distance to INT32_MAX exceeds INT32_MAX: still any trial.
  unbounded.follow({-1, 1});
  EXPECT_EQ(unbounded.classify(kPlant, kMax, 1), Follow::kNewer);
  unbounded.follow({kMin, 1});
  EXPECT_EQ(unbounded.classify(kPlant, kMax, 1), Follow::kNewer);
}

TEST(TrialFollower, ANegativeMaxAheadIsTakenAsZero) {
  TrialFollower f(kPlant, -5);
  f.follow({3, 1});
  EXPECT_EQ(f.classify(kPlant, 3, 2), Follow::kNewer);
  EXPECT_EQ(f.classify(kPlant, 4, 1), Follow::kAhead);
}

TEST(TrialFollower, AheadNearTheLimitsOfTheTrialNumberDoesNotOverflow) {
  TrialFollower five(kPlant, 5);
  five.follow({kMax - 3, 1});
  EXPECT_EQ(five.classify(kPlant, kMax, 1), Follow::kNewer);  // 3 ahead
  five.follow({kMax - 6, 1});
  EXPECT_EQ(five.classify(kPlant, kMax, 1), Follow::kAhead);  // 6 ahead
  // kMax - kMin = 2^32 - 1 does not fit in int32: computed wide, it is far ahead.
  five.follow({kMin, 1});
  EXPECT_EQ(five.classify(kPlant, kMax, 1), Follow::kAhead);
  EXPECT_EQ(five.classify(kPlant, kMin + 5, 1), Follow::kNewer);
  EXPECT_EQ(five.classify(kPlant, kMin + 6, 1), Follow::kAhead);

  // The largest bounded max_ahead, INT32_MAX - 1.
  TrialFollower wide(kPlant, kMax - 1);
  wide.follow({0, 1});
  EXPECT_EQ(wide.classify(kPlant, kMax - 1, 1), Follow::kNewer);
  EXPECT_EQ(wide.classify(kPlant, kMax, 1), Follow::kAhead);
  wide.follow({-1, 1});
  EXPECT_EQ(wide.classify(kPlant, kMax - 2, 1), Follow::kNewer);
  EXPECT_EQ(wide.classify(kPlant, kMax - 1, 1), Follow::kAhead);
  EXPECT_EQ(wide.classify(kPlant, kMax, 1), Follow::kAhead);
}

TEST(TrialFollower, AnotherPlantIsOtherPlantWhateverItCarries) {
  TrialFollower f(kPlant, 0);
  f.follow({3, 1});
  for (const std::uint32_t plant : {0u, kPlant + 1, 4242u}) {
    EXPECT_EQ(f.classify(plant, 3, 1), Follow::kOtherPlant);
    EXPECT_EQ(f.classify(plant, 1000, 1), Follow::kOtherPlant);
    EXPECT_EQ(f.classify(plant, 3, 0), Follow::kOtherPlant);
  }
}

TEST(TrialFollower, AttemptZeroIsInvalid) {
  TrialFollower f(kPlant, 1);
  f.follow({3, 1});
  expectEach(f, Follow::kInvalid,
             {{3, 0, "the current trial"},
              {2, 0, "an earlier trial"},
              {4, 0, "the next trial"},
              {1000, 0, "a trial far ahead"}});
}

TEST(TrialFollower, AttemptsThatJumpOrRepeat) {
  TrialFollower f(kPlant, 1);
  f.follow({2, 1});
  // Attempts 2 and 3 were missed: 4 is newer, and once followed 2 and 3 are stale.
  EXPECT_EQ(f.classify(kPlant, 2, 4), Follow::kNewer);
  f.follow({2, 4});
  EXPECT_EQ(f.classify(kPlant, 2, 4), Follow::kCurrent);
  EXPECT_EQ(f.classify(kPlant, 2, 4), Follow::kCurrent);
  EXPECT_EQ(f.classify(kPlant, 2, 3), Follow::kStale);
  EXPECT_EQ(f.classify(kPlant, 2, 2), Follow::kStale);
  EXPECT_EQ(f.classify(kPlant, 2, 1), Follow::kStale);
  EXPECT_EQ(f.classify(kPlant, 3, 1), Follow::kNewer);
}

TEST(TrialFollower, FollowTakesWhatItIsGiven) {
  // follow() trusts the caller (who has classified the message): it does not compare.
  TrialFollower f(kPlant);
  f.follow({5, 2});
  f.follow({1, 1});
  EXPECT_EQ(*f.current(), (AttemptId{1, 1}));
  EXPECT_EQ(f.classify(kPlant, 5, 2), Follow::kNewer);
}

TEST(TrialFollower, ObserveCountsAndClassifyDoesNot) {
  TrialFollower f(kPlant, 1);
  EXPECT_EQ(f.summary(), "");
  EXPECT_EQ(f.observe(kPlant, 0, 1), Follow::kNewer);
  f.follow({0, 1});
  for (int i = 0; i < 3; ++i) EXPECT_EQ(f.observe(kPlant, 0, 1), Follow::kCurrent);
  EXPECT_EQ(f.observe(kPlant, -1, 1), Follow::kStale);
  EXPECT_EQ(f.observe(kPlant, 5, 1), Follow::kAhead);
  EXPECT_EQ(f.observe(kPlant + 1, 0, 1), Follow::kOtherPlant);
  EXPECT_EQ(f.observe(kPlant + 1, 0, 1), Follow::kOtherPlant);
  EXPECT_EQ(f.observe(kPlant, 0, 0), Follow::kInvalid);
  for (int i = 0; i < 10; ++i) (void)f.classify(kPlant, 0, 1);

  EXPECT_EQ(f.count(Follow::kCurrent), 3u);
  EXPECT_EQ(f.count(Follow::kNewer), 1u);
  EXPECT_EQ(f.count(Follow::kStale), 1u);
  EXPECT_EQ(f.count(Follow::kAhead), 1u);
  EXPECT_EQ(f.count(Follow::kOtherPlant), 2u);
  EXPECT_EQ(f.count(Follow::kInvalid), 1u);
  EXPECT_EQ(f.summary(), "3 current, 1 newer, 1 stale, 1 ahead, 2 other plant, 1 invalid");
}

TEST(TrialFollower, SummaryLeavesOutClassesNeverSeen) {
  TrialFollower f(kPlant);
  f.follow({4, 1});
  for (int i = 0; i < 12; ++i) (void)f.observe(kPlant, 4, 1);
  EXPECT_EQ(f.summary(), "12 current");
  (void)f.observe(kPlant, 4, 2);
  for (int i = 0; i < 32; ++i) (void)f.observe(kPlant, 3, 1);
  EXPECT_EQ(f.summary(), "12 current, 1 newer, 32 stale");
  EXPECT_EQ(f.count(Follow::kAhead), 0u);
}

}  // namespace
}  // namespace flexarm::protocol
