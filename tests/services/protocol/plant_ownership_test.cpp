#include "protocol/plant_ownership.hpp"

#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

namespace flexarm::protocol {
namespace {

using Verdict = PlantOwnership::Verdict;

// The verdicts of a sequence of (plant, participant) statuses.
std::vector<Verdict> verdicts(PlantOwnership& o,
                              const std::vector<std::pair<std::uint32_t, std::string>>& seen) {
  std::vector<Verdict> out;
  for (const auto& [plant, participant] : seen)
    out.push_back(o.observe(plant, participant).verdict);
  return out;
}

// The first participant owns the plant; its statuses again change nothing; other plants have
// their own owners.
TEST(PlantOwnership, TheFirstToAnnounceOwnsThePlant) {
  PlantOwnership o;
  EXPECT_EQ(verdicts(o, {{1, "A"}, {1, "A"}, {2, "B"}, {2, "B"}}),
            std::vector<Verdict>(4, Verdict::kOwner));
  EXPECT_TRUE(o.conflicts().empty());
}

// A restarted plant is a new participant and the old one is gone: taken over, no conflict,
// however often it restarts.
TEST(PlantOwnership, ARestartedPlantTakesItsIdOver) {
  PlantOwnership o;
  ASSERT_EQ(o.observe(0, "A").verdict, Verdict::kOwner);
  const PlantOwnership::Observation b = o.observe(0, "B");
  EXPECT_EQ(b.verdict, Verdict::kTakenOver);
  EXPECT_EQ(b.first, "A");
  EXPECT_EQ(b.second, "B");
  EXPECT_EQ(verdicts(o, {{0, "B"}, {0, "C"}, {0, "C"}}),
            (std::vector<Verdict>{Verdict::kOwner, Verdict::kTakenOver, Verdict::kOwner}));
  EXPECT_TRUE(o.conflicts().empty());
}

// Two alive participants with one id: their statuses alternate. The earlier owner heard again
// after the other took over is the conflict, reported once, naming the plant and both; after
// that the plant's statuses are kKnown.
TEST(PlantOwnership, TwoParticipantsAnnouncingOneIdAreAConflictReportedOnce) {
  PlantOwnership o;
  ASSERT_EQ(o.observe(3, "01.0f.aa").verdict, Verdict::kOwner);
  ASSERT_EQ(o.observe(3, "01.0f.bb").verdict, Verdict::kTakenOver);
  const PlantOwnership::Observation c = o.observe(3, "01.0f.aa");
  ASSERT_EQ(c.verdict, Verdict::kConflict);
  EXPECT_EQ(c.first, "01.0f.aa");
  EXPECT_EQ(c.second, "01.0f.bb");
  EXPECT_NE(c.message.find("plant id 3"), std::string::npos) << c.message;
  EXPECT_NE(c.message.find("01.0f.aa"), std::string::npos) << c.message;
  EXPECT_NE(c.message.find("01.0f.bb"), std::string::npos) << c.message;
  EXPECT_EQ(o.observe(3, "01.0f.bb").verdict, Verdict::kKnown);
  EXPECT_EQ(o.observe(3, "01.0f.aa").verdict, Verdict::kKnown);
  EXPECT_EQ(o.conflicts(), std::vector<std::uint32_t>{3});
  // Another plant is not affected.
  EXPECT_EQ(o.observe(4, "01.0f.aa").verdict, Verdict::kOwner);
}

// With the lab's plant ids, a plant outside them is refused once, naming it, its
// participant and the lab's ids.
TEST(PlantOwnership, APlantOutsideTheLabIsRefusedOnce) {
  PlantOwnership o({0, 1, 2, 3});
  EXPECT_EQ(o.observe(2, "A").verdict, Verdict::kOwner);
  const PlantOwnership::Observation out = o.observe(7, "B");
  ASSERT_EQ(out.verdict, Verdict::kOutside);
  EXPECT_NE(out.message.find("plant id 7"), std::string::npos) << out.message;
  EXPECT_NE(out.message.find("B"), std::string::npos) << out.message;
  EXPECT_NE(out.message.find("0, 1, 2, 3"), std::string::npos) << out.message;
  EXPECT_EQ(o.observe(7, "B").verdict, Verdict::kKnown);
  EXPECT_TRUE(o.conflicts().empty());
}

}  // namespace
}  // namespace flexarm::protocol
