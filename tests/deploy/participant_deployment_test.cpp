// The deployment settings that services/dds applies on top of a participant profile:
// FLEXARM_INTERFACE (UDPv4 interface whitelist) and FLEXARM_DISCOVERY_SERVER (the server list
// of the discovery-client profiles). Participants here use 127.0.0.1 only (loopback profile,
// or a whitelist of 127.0.0.1 and a discovery server on 127.0.0.1), domain 166.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "dds/participant.hpp"
#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "flexarm_idl/flexarm.h"

extern char** environ;

namespace {

constexpr int kDomain = 166;
const std::string kProfiles = FLEXARM_SOURCE_DIR "/deploy/profiles/flexarm.xml";

// Sets an environment variable for the scope of the object, then restores it.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value != nullptr) {
      setenv(name, value, 1);
    } else {
      unsetenv(name);
    }
  }
  ~ScopedEnv() {
    if (old_.empty()) {
      unsetenv(name_);
    } else {
      setenv(name_, old_.c_str(), 1);
    }
  }

 private:
  const char* name_;
  std::string old_;
};

flexarm::dds::DdsOptions options(const std::string& profile) {
  flexarm::dds::DdsOptions o;
  o.domain_id = kDomain;
  o.profile_file = kProfiles;
  o.participant_profile = profile;
  return o;
}

TEST(DeploymentEnvironment, ReadsTheWhitelistAndTheServers) {
  ScopedEnv a("FLEXARM_INTERFACE", "10.0.0.5,127.0.0.1");
  ScopedEnv b("FLEXARM_DISCOVERY_SERVER", "rig:11811;10.0.0.6:11812");
  flexarm::dds::DdsOptions o;
  flexarm::dds::apply_deployment_environment(o);
  EXPECT_EQ(o.interface_whitelist, (std::vector<std::string>{"10.0.0.5", "127.0.0.1"}));
  EXPECT_EQ(o.discovery_servers, "rig:11811;10.0.0.6:11812");
}

TEST(DeploymentEnvironment, UnsetOrEmptyLeavesTheOptions) {
  ScopedEnv a("FLEXARM_INTERFACE", "");
  ScopedEnv b("FLEXARM_DISCOVERY_SERVER", nullptr);
  flexarm::dds::DdsOptions o;
  o.interface_whitelist = {"127.0.0.1"};
  o.discovery_servers = "127.0.0.1:11811";
  flexarm::dds::apply_deployment_environment(o);
  EXPECT_EQ(o.interface_whitelist, std::vector<std::string>{"127.0.0.1"});
  EXPECT_EQ(o.discovery_servers, "127.0.0.1:11811");
}

TEST(DeploymentEnvironment, ABadAddressIsNamedWithTheVariable) {
  for (const char* bad : {"10.0.0", "10.0.0.5,,127.0.0.1", "eth0", "10.0.0.5,"}) {
    ScopedEnv a("FLEXARM_INTERFACE", bad);
    flexarm::dds::DdsOptions o;
    try {
      flexarm::dds::apply_deployment_environment(o);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("FLEXARM_INTERFACE"), std::string::npos) << what;
      EXPECT_NE(what.find(bad), std::string::npos) << what;
    }
  }
}

TEST(DeploymentParticipant, WhitelistedParticipantsMatch) {
  flexarm::dds::DdsOptions o = options("flexarm_participant_loopback");
  o.interface_whitelist = {"127.0.0.1"};
  flexarm::dds::DdsParticipant a(o);
  flexarm::dds::DdsParticipant b(o);
  flexarm::dds::Writer<ilc::TrialState> writer(a, "deploy_test/whitelist", "control_writer");
  flexarm::dds::Reader<ilc::TrialState> reader(b, "deploy_test/whitelist", "control_reader",
                                               flexarm::dds::ReaderMode::Queue);
  EXPECT_TRUE(reader.wait_for_matched(1, std::chrono::seconds(10)));
  ilc::TrialState s;
  s.trial(7);
  ASSERT_TRUE(writer.write(s));
  ASSERT_TRUE(reader.wait(std::chrono::seconds(5)));
  EXPECT_EQ(reader.try_pop()->trial(), 7);
}

TEST(DeploymentParticipant, AnUnparsableServerListIsRefusedWithItsText) {
  flexarm::dds::DdsOptions o = options("flexarm_discovery_client");
  o.interface_whitelist = {"127.0.0.1"};
  o.discovery_servers = "127.0.0.1:not-a-port";
  try {
    flexarm::dds::DdsParticipant p(o);
    ADD_FAILURE() << "accepted " << o.discovery_servers;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("127.0.0.1:not-a-port"), std::string::npos) << e.what();
  }
}

TEST(DeploymentParticipant, ServersAreIgnoredByAProfileThatIsNoClient) {
  flexarm::dds::DdsOptions o = options("flexarm_participant_loopback");
  o.discovery_servers = "127.0.0.1:11866";
  EXPECT_NO_THROW(flexarm::dds::DdsParticipant p(o));
}

// Two discovery clients find each other only through the server that FLEXARM_DISCOVERY_SERVER
// names (the profile's default address, 127.0.0.1:11811, has no server in this test).
TEST(DeploymentParticipant, ClientsMeetThroughTheServerTheyAreGiven) {
  if (std::system("command -v fast-discovery-server >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "fast-discovery-server (fastdds-tools) is not installed";
  }
  const std::string port = "11866";
  std::vector<std::string> args = {"fast-discovery-server", "-i", "0", "-l", "127.0.0.1", "-p",
                                   port};
  std::vector<char*> argv;
  for (std::string& s : args) argv.push_back(s.data());
  argv.push_back(nullptr);
  pid_t server = 0;
  ASSERT_EQ(posix_spawnp(&server, "fast-discovery-server", nullptr, nullptr, argv.data(), environ),
            0);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  {
    flexarm::dds::DdsOptions o = options("flexarm_discovery_client");
    o.interface_whitelist = {"127.0.0.1"};
    o.discovery_servers = "127.0.0.1:" + port;
    flexarm::dds::DdsParticipant a(o);
    flexarm::dds::DdsParticipant b(o);
    flexarm::dds::Writer<ilc::TrialState> writer(a, "deploy_test/server", "control_writer");
    flexarm::dds::Reader<ilc::TrialState> reader(b, "deploy_test/server", "control_reader",
                                                 flexarm::dds::ReaderMode::Queue);
    EXPECT_TRUE(reader.wait_for_matched(1, std::chrono::seconds(15)));
    ilc::TrialState s;
    s.trial(3);
    EXPECT_TRUE(writer.write(s));
    EXPECT_TRUE(reader.wait(std::chrono::seconds(5)));
  }
  kill(server, SIGTERM);
  int status = 0;
  waitpid(server, &status, 0);
}

}  // namespace
