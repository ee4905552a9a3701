// ParticipantIdLease in a private directory (not /dev/shm): the choice of a participant id.
// No DDS participant is created; UDP ports of the test's domain are bound briefly to test
// them (nothing is sent).
#include "dds/participant_id.hpp"

#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

namespace flexarm::dds {
namespace {

namespace fs = std::filesystem;

int testDomain() {
  const char* v = std::getenv("FLEXARM_TEST_DOMAIN");
  return v != nullptr ? std::atoi(v) : FLEXARM_DEFAULT_TEST_DOMAIN;
}

class ParticipantIdTest : public ::testing::Test {
 protected:
  ParticipantIdTest()
      : dir_(fs::path(::testing::TempDir()) /
             ("participant_id_" + std::to_string(::getpid()) + "_" +
              ::testing::UnitTest::GetInstance()->current_test_info()->name())) {
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  ~ParticipantIdTest() override { fs::remove_all(dir_); }

  std::optional<ParticipantIdLease> acquire(int max_id = 119) {
    return ParticipantIdLease::acquire(domain_, max_id, dir_.string());
  }

  const int domain_ = testDomain();
  const fs::path dir_;
};

TEST_F(ParticipantIdTest, TakesTheLowestIdNoOtherLeaseHolds) {
  std::optional<ParticipantIdLease> a = acquire();
  ASSERT_TRUE(a);
  EXPECT_EQ(a->id(), 0);
  std::optional<ParticipantIdLease> b = acquire();  // a holds 0 (an flock per open file)
  ASSERT_TRUE(b);
  EXPECT_EQ(b->id(), 1);
  a.reset();  // released, as by a process that exits or is killed
  std::optional<ParticipantIdLease> c = acquire();
  ASSERT_TRUE(c);
  EXPECT_EQ(c->id(), 0);
}

TEST_F(ParticipantIdTest, SkipsAnIdWhoseSharedMemoryPortHasAListenerLock) {
  // A port file alone is what a participant leaves when it exits normally: not in the way.
  std::ofstream(dir_ / ("fastrtps_port" + std::to_string(7400 + 250 * domain_ + 11)));
  std::optional<ParticipantIdLease> a = acquire();
  ASSERT_TRUE(a);
  EXPECT_EQ(a->id(), 0);
  a.reset();
  // Its listener lock: a participant listens there, or one was killed (the file stays).
  // Id 0's user unicast port 7400 + 250 d + 11, then id 1's metatraffic port + 10 + 2.
  std::ofstream(dir_ / ("fastrtps_port" + std::to_string(7400 + 250 * domain_ + 11) + "_el"));
  a = acquire();
  ASSERT_TRUE(a);
  EXPECT_EQ(a->id(), 1);
  a.reset();
  std::ofstream(dir_ / ("fastrtps_port" + std::to_string(7400 + 250 * domain_ + 12) + "_el"));
  std::optional<ParticipantIdLease> b = acquire();
  ASSERT_TRUE(b);
  EXPECT_EQ(b->id(), 2);
}

TEST_F(ParticipantIdTest, SkipsAnIdWhoseUdpPortIsBound) {
  const int s = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(s, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = htons(static_cast<std::uint16_t>(7400 + 250 * domain_ + 10));  // id 0
  ASSERT_EQ(::bind(s, reinterpret_cast<const sockaddr*>(&addr), sizeof addr), 0);
  std::optional<ParticipantIdLease> a = acquire();
  ::close(s);
  ASSERT_TRUE(a);
  EXPECT_EQ(a->id(), 1);
}

TEST_F(ParticipantIdTest, AnIdGivenUpOnIsNotTakenAgainByThisProcess) {
  // The given-up ids are kept for the whole process: this test uses the next domain id (also
  // reserved for this test executable, tests/services/CMakeLists.txt) so that the others
  // start from id 0.
  const int domain = domain_ + 1;
  std::optional<ParticipantIdLease> a = ParticipantIdLease::acquire(domain, 119, dir_.string());
  ASSERT_TRUE(a);
  EXPECT_EQ(a->id(), 0);
  a->give_up();  // its participant could not be created
  a.reset();
  std::optional<ParticipantIdLease> b = ParticipantIdLease::acquire(domain, 119, dir_.string());
  ASSERT_TRUE(b);
  EXPECT_EQ(b->id(), 1);
}

TEST_F(ParticipantIdTest, NoneWhenEveryIdIsTaken) {
  std::optional<ParticipantIdLease> a = acquire(1), b = acquire(1);
  ASSERT_TRUE(a && b);
  EXPECT_FALSE(acquire(1).has_value());
}

TEST_F(ParticipantIdTest, RejectsDomainsAndIdsOutsideThePortFormula) {
  EXPECT_THROW(ParticipantIdLease::acquire(233, 1, dir_.string()), std::invalid_argument);
  EXPECT_THROW(ParticipantIdLease::acquire(-1, 1, dir_.string()), std::invalid_argument);
  EXPECT_THROW(ParticipantIdLease::acquire(domain_, 120, dir_.string()), std::invalid_argument);
}

}  // namespace
}  // namespace flexarm::dds
