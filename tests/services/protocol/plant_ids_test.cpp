#include "protocol/plant_ids.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace flexarm::protocol {
namespace {

TEST(ParsePlantIds, ListsRangesAndErrors) {
  EXPECT_EQ(parsePlantIds("0"), std::vector<std::uint32_t>{0});
  EXPECT_EQ(parsePlantIds("3,1,2,1"), (std::vector<std::uint32_t>{1, 2, 3}));
  EXPECT_EQ(parsePlantIds("0-3,7"), (std::vector<std::uint32_t>{0, 1, 2, 3, 7}));
  EXPECT_EQ(parsePlantIds("0-31").size(), 32u);
  for (const char* bad : {"", "1,,2", "a", "-3", "5-2", "1-", "99999999999", "1.5"}) {
    SCOPED_TRACE(bad);
    try {
      (void)parsePlantIds(bad);
      FAIL() << "accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("--plant-ids"), std::string::npos) << e.what();
    }
  }
}

TEST(FormatIndices, ListsAndTruncates) {
  EXPECT_EQ(formatIndices({}), "");
  EXPECT_EQ(formatIndices({3, 17, 18}), "3, 17, 18");
  EXPECT_EQ(formatIndices({1, 2, 3, 4}, 2), "1, 2, ... (2 more)");
}

}  // namespace
}  // namespace flexarm::protocol
