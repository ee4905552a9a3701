// PacketCapture's port arithmetic: the RTPS well-known ports of a domain (RTPS 2.3, 9.6.1.1:
// PB 7400, DG 250) and the capture filter made of them.
#include "run/packet_capture.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace {

using flexarm::run::captureFilter;
using flexarm::run::rtpsPorts;

TEST(PacketCapture, PortsOfADomainAreItsBlockOf250) {
  // Domain 0: discovery multicast 7400, participant 0's metatraffic unicast 7410, user 7411.
  EXPECT_EQ(rtpsPorts(0).first, 7400);
  EXPECT_EQ(rtpsPorts(0).last, 7649);
  // 7400 + 250 * 169 = 49650; the last participant id the leases hand out, 119, has its user
  // unicast port at 49650 + 11 + 2 * 119 = 49899, the last of the block.
  EXPECT_EQ(rtpsPorts(169).first, 49650);
  EXPECT_EQ(rtpsPorts(169).last, 49899);
  EXPECT_EQ(captureFilter(169), "udp portrange 49650-49899");
}

TEST(PacketCapture, TheLastDomainStopsAtPort65535) {
  EXPECT_EQ(rtpsPorts(232).first, 65400);  // 7400 + 250 * 232
  EXPECT_EQ(rtpsPorts(232).last, 65535);
}

TEST(PacketCapture, ADomainOutsideTheRangeIsNamed) {
  for (const int bad : {-1, 233}) {
    try {
      (void)rtpsPorts(bad);
      ADD_FAILURE() << bad << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(std::to_string(bad)), std::string::npos) << e.what();
    }
  }
}

}  // namespace
