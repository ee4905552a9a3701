#include "protocol/trial_control.hpp"

#include <gtest/gtest.h>

#include "flexarm_idl/names.hpp"
#include "protocol/record_checks.hpp"

namespace flexarm::protocol {
namespace {

// Every field lands where the IDL says, including values at the edges of their types (a
// builder that swapped trial and attempt, or narrowed one, fails here).
TEST(TrialControl, CarriesEveryFieldAsGiven) {
  const ilc::TrialControl c = trialControl(7, AttemptId{-1, 4294967295u}, ilc::TRIAL_START, 375);
  EXPECT_EQ(c.plant_id(), 7u);
  EXPECT_EQ(c.trial(), -1);
  EXPECT_EQ(c.attempt(), 4294967295u);
  EXPECT_EQ(c.command(), ilc::TRIAL_START);
  EXPECT_EQ(c.samples(), 375u);

  const ilc::TrialControl d = trialControl(0, AttemptId{2147483647, 2}, ilc::TRIAL_ABORT, 0);
  EXPECT_EQ(d.trial(), 2147483647);
  EXPECT_EQ(d.attempt(), 2u);
  EXPECT_EQ(d.command(), ilc::TRIAL_ABORT);
  EXPECT_EQ(d.samples(), 0u);
}

// What it builds for a real attempt is what checkTrialControl() accepts; a forged one (attempt
// 0, wrong N) is built as asked and refused by the check, naming the field.
TEST(TrialControl, BuildsWhatTheCheckAcceptsAndForgesWhatItRefuses) {
  for (const ilc::TrialCommandKind kind :
       {ilc::TRIAL_RESET, ilc::TRIAL_START, ilc::TRIAL_ABORT, ilc::EXPERIMENT_DONE}) {
    EXPECT_FALSE(checkTrialControl(trialControl(0, AttemptId{3, 1}, kind, 375), 375))
        << ilc::name(kind);
  }
  const std::optional<Rejection> zero =
      checkTrialControl(trialControl(0, AttemptId{3, 0}, ilc::TRIAL_RESET, 375), 375);
  ASSERT_TRUE(zero);
  EXPECT_EQ(zero->field, "attempt");
  const std::optional<Rejection> samples =
      checkTrialControl(trialControl(0, AttemptId{3, 1}, ilc::TRIAL_START, 376), 375);
  ASSERT_TRUE(samples);
  EXPECT_EQ(samples->field, "samples");
  EXPECT_EQ(samples->value, "376");
}

}  // namespace
}  // namespace flexarm::protocol
