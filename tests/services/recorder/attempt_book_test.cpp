// AttemptBook without a database: statuses as records arrive, the trial row of the used
// attempt, ratios, the identification trial, and a book resumed from stored rows.
#include "recorder/attempt_book.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace flexarm::recorder {
namespace {

using protocol::AttemptId;
using recorder_db::AttemptRow;

constexpr int kN = 4;

// r(t) = 0.1 t, t = 0 .. 4.
Eigen::VectorXd reference() {
  Eigen::VectorXd r(kN + 1);
  for (int t = 0; t <= kN; ++t) r(t) = 0.1 * t;
  return r;
}

// y = r - e with e(1 .. 4) = (0, -max, 0, 0): max |e| = max, rms = max / 2 (sqrt(max^2 / 4)).
std::vector<double> withMaxError(double max) {
  std::vector<double> y(kN + 1);
  for (int t = 0; t <= kN; ++t) y[t] = 0.1 * t;
  y[2] += max;
  return y;
}

struct Calls {
  int encoder = 0, estimate = 0;
};

AttemptBook book(Calls* calls = nullptr, double stored_max = 0.4) {
  return AttemptBook(0, reference(),
                     [calls, stored_max](const AttemptId&, AttemptBook::Series which) {
                       if (calls) ++(which == AttemptBook::Series::kEncoder ? calls->encoder
                                                                            : calls->estimate);
                       return withMaxError(stored_max);
                     });
}

TEST(AttemptBookTest, StatusesFollowTheRecords) {
  Calls calls;
  AttemptBook b = book(&calls);
  AttemptBook::Changes c = b.seen({1, 1});
  EXPECT_EQ(c.attempts, (std::vector<AttemptRow>{{0, 1, 1, "incomplete", ""}}));
  EXPECT_TRUE(b.seen({1, 1}).attempts.empty()) << "nothing changed";
  c = b.plantRecord({1, 1}, false, "stopped", 10, 20, withMaxError(0.1));
  EXPECT_EQ(c.attempts, (std::vector<AttemptRow>{{0, 1, 1, "aborted", "stopped"}}));
  ASSERT_EQ(c.notes.size(), 1u);
  EXPECT_TRUE(c.trial_rows.empty());
  // Attempt 2: completed without its estimate, then used with it.
  c = b.plantRecord({1, 2}, true, "", 30, 40, withMaxError(0.2));
  EXPECT_EQ(c.attempts, (std::vector<AttemptRow>{{0, 1, 2, "completed", ""}}));
  EXPECT_TRUE(c.trial_rows.empty());
  c = b.estimateRecord({1, 2}, withMaxError(0.05));
  EXPECT_EQ(c.attempts, (std::vector<AttemptRow>{{0, 1, 2, "used", ""}}));
  ASSERT_EQ(c.trial_rows.size(), 1u);
  const recorder_db::TrialRow& row = c.trial_rows[0];
  EXPECT_EQ(row.iteration, 1);
  EXPECT_EQ(row.attempt, 2u);
  EXPECT_EQ(row.start_ns, 30u);
  EXPECT_EQ(row.end_ns, 40u);
  EXPECT_EQ(row.samples, static_cast<std::uint32_t>(kN));
  EXPECT_NEAR(row.max_error_encoder, 0.2, 1e-15);
  EXPECT_NEAR(row.rms_error_encoder, 0.1, 1e-15);
  EXPECT_NEAR(row.max_error_estimate, 0.05, 1e-15);
  EXPECT_TRUE(std::isnan(row.ratio)) << "no trial 0 yet";
  EXPECT_EQ(b.used(1), std::optional<std::uint32_t>(2));
  EXPECT_EQ(b.status({1, 1}), "aborted");
  EXPECT_EQ(b.status({1, 7}), "");
  EXPECT_EQ(calls.encoder + calls.estimate, 0) << "the series were in memory";
  // Attempt 3 with both records replaces attempt 2.
  b.estimateRecord({1, 3}, withMaxError(0.05));
  c = b.plantRecord({1, 3}, true, "", 50, 60, withMaxError(0.1));
  EXPECT_EQ(c.attempts, (std::vector<AttemptRow>{{0, 1, 2, "completed", ""},
                                                 {0, 1, 3, "used", ""}}));
  ASSERT_EQ(c.trial_rows.size(), 1u);
  EXPECT_EQ(c.trial_rows[0].attempt, 3u);
  EXPECT_NEAR(b.trialRows().at(1).max_error_encoder, 0.1, 1e-15);
  // A late estimate of the aborted attempt changes nothing.
  c = b.estimateRecord({1, 1}, withMaxError(0.05));
  EXPECT_TRUE(c.attempts.empty());
  EXPECT_TRUE(c.trial_rows.empty());
  EXPECT_EQ(b.attempts(), (std::vector<AttemptId>{{1, 1}, {1, 2}, {1, 3}}));
}

// ratio = max_error_encoder / trial 0's; trial 0's own is 1, NaN when its error is 0.
TEST(AttemptBookTest, RatiosFollowTrialZero) {
  AttemptBook b = book();
  b.plantRecord({2, 1}, true, "", 0, 0, withMaxError(0.1));
  b.estimateRecord({2, 1}, withMaxError(0.1));
  b.plantRecord({0, 1}, true, "", 0, 0, withMaxError(0.4));
  AttemptBook::Changes c = b.estimateRecord({0, 1}, withMaxError(0.1));
  ASSERT_EQ(c.trial_rows.size(), 2u);
  EXPECT_EQ(c.trial_rows[0].iteration, 0);
  EXPECT_DOUBLE_EQ(c.trial_rows[0].ratio, 1.0);
  EXPECT_NEAR(c.trial_rows[1].ratio, 0.25, 1e-15);
  b.plantRecord({0, 2}, true, "", 0, 0, withMaxError(0.0));
  c = b.estimateRecord({0, 2}, withMaxError(0.1));
  ASSERT_EQ(c.trial_rows.size(), 2u);
  EXPECT_TRUE(std::isnan(c.trial_rows[0].ratio));
  EXPECT_TRUE(std::isnan(c.trial_rows[1].ratio));
}

TEST(AttemptBookTest, TheIdentificationTrialNeedsNoEstimateAndHasNoRow) {
  AttemptBook b = book();
  AttemptBook::Changes c = b.plantRecord({-1, 1}, true, "", 0, 0, {0.0, 1.0});
  EXPECT_EQ(c.attempts, (std::vector<AttemptRow>{{0, -1, 1, "used", ""}}));
  EXPECT_TRUE(c.trial_rows.empty());
  EXPECT_TRUE(b.trialRows().empty());
}

// Resumed from a database whose last writes were cut short: attempt 2 of trial 3 has both
// records but is still marked completed and trial 3's row is attempt 1's. resume() corrects
// both, reading attempt 2's series from the database (the source).
TEST(AttemptBookTest, AResumedBookCorrectsWhatWasCutShort) {
  Calls calls;
  AttemptBook b = book(&calls, 0.3);
  AttemptBook::Stored stored;
  stored.attempts = {{0, 3, 1, "used", ""}, {0, 3, 2, "completed", ""}, {0, 4, 1, "incomplete", ""}};
  stored.plant_trials = {{0, 3, 1, "completed", 1, 2, 0, "", kN + 1},
                         {0, 3, 2, "completed", 3, 4, 0, "", kN + 1}};
  stored.estimate_trials = {{0, 3, 1, "model", kN + 1, 0, ""}, {0, 3, 2, "model", kN + 1, 0, ""}};
  stored.command_trials = {{0, 3, 2, kN, kN}};
  stored.trial_rows = {{0, 3, 1, 1, 2, kN, 0.5, 0.5, 0.25, 0.25, std::nan("")}};
  const AttemptBook::Changes c = b.resume(stored);
  EXPECT_EQ(c.attempts, (std::vector<AttemptRow>{{0, 3, 1, "completed", ""},
                                                 {0, 3, 2, "used", ""}}));
  ASSERT_EQ(c.trial_rows.size(), 1u);
  EXPECT_EQ(c.trial_rows[0].attempt, 2u);
  EXPECT_EQ(c.trial_rows[0].start_ns, 3u);
  EXPECT_NEAR(c.trial_rows[0].max_error_encoder, 0.3, 1e-15);
  EXPECT_EQ(calls.encoder, 1);
  EXPECT_EQ(calls.estimate, 1);
  EXPECT_TRUE(b.hasCommandRecord({3, 2}));
  EXPECT_FALSE(b.hasCommandRecord({3, 1}));
  EXPECT_EQ(b.status({4, 1}), "incomplete");
  // Consistent rows resume without a change.
  AttemptBook again = book();
  stored.attempts = {{0, 3, 1, "completed", ""}, {0, 3, 2, "used", ""},
                     {0, 4, 1, "incomplete", ""}};
  stored.trial_rows = {c.trial_rows[0]};
  const AttemptBook::Changes none = again.resume(stored);
  EXPECT_TRUE(none.attempts.empty());
  EXPECT_TRUE(none.trial_rows.empty());
  // A replayed PlantTrial of a stored attempt changes nothing.
  EXPECT_TRUE(again.plantRecord({3, 2}, true, "", 3, 4, withMaxError(9.0)).attempts.empty());
}

}  // namespace
}  // namespace flexarm::recorder
