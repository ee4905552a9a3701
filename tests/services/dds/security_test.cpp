// DDS Security as Fast DDS 2.9 enforces it with the set-up of tools/lab secure-init: who sees
// and writes what on flexarm/command, and what a tampered document does. Each test has its own
// domain (185-187); the directory comes from tools/security/secure_init.sh, run per process.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include "dds/participant.hpp"
#include "dds/reader.hpp"
#include "dds/topics.hpp"
#include "dds/writer.hpp"
#include "flexarm_idl/flexarm.h"

namespace flexarm::dds {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

const fs::path& securityDir() {
  static const fs::path dir = [] {
    const fs::path d =
        fs::path(::testing::TempDir()) / ("flexarm_security_" + std::to_string(::getpid()));
    const std::string cmd = std::string(FLEXARM_SOURCE_DIR "/tools/security/secure_init.sh --dir ") +
                            d.string() + " --force > /dev/null";
    if (std::system(cmd.c_str()) != 0) ADD_FAILURE() << "secure_init.sh failed: " << cmd;
    return d;
  }();
  return dir;
}

DdsOptions options(int domain, const std::string& name, const std::string& identity,
                   const fs::path& dir = securityDir()) {
  DdsOptions o;
  o.domain_id = domain;
  o.profile_file = FLEXARM_SOURCE_PROFILES;
  o.participant_profile = std::string(profile::kParticipantLoopback);
  o.name = name;
  if (!identity.empty()) {
    o.security_dir = dir.string();
    o.security_identity = identity;
  }
  return o;
}

ilc::ActuatorCommand command(std::uint32_t index, double u) {
  ilc::ActuatorCommand c;
  c.plant_id(0);
  c.trial(0);
  c.index(index);
  c.u(u);
  c.u_fb(u);
  c.u_ilc(0.0);
  return c;
}

// The readers here are the recorder's, best effort: a sample sent while the secure match is
// still being completed on the reader's side (its crypto tokens for the writer) is lost and
// not repaired. So the writer keeps sending make(0), make(1), .. one every 20 ms,
// until `n` have arrived or `timeout` has passed.
template <typename Make>
bool sendUntilReceived(Writer<ilc::ActuatorCommand>& writer,
                       const Reader<ilc::ActuatorCommand>& reader, std::uint64_t n,
                       std::chrono::milliseconds timeout, Make make) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  for (std::uint32_t t = 0; reader.received() < n && std::chrono::steady_clock::now() < until;
       ++t) {
    if (!writer.write(make(t))) return false;
    std::this_thread::sleep_for(20ms);
  }
  return reader.received() >= n;
}

// A participant without an identity is not authenticated (allow_unauthenticated_participants
// false): it matches nobody, so it reads no command and none of its commands reaches the plant.
TEST(Security, ParticipantWithoutIdentitySeesNothingAndCannotInject) {
  constexpr int kDomain = 185;
  DdsParticipant controller(options(kDomain, "sec-controller", "controller"));
  DdsParticipant plant(options(kDomain, "sec-plant", "plant"));
  DdsParticipant stranger(options(kDomain, "sec-stranger", ""));

  Writer<ilc::ActuatorCommand> real(controller, topic::kCommand, profile::kLoopWriter);
  Reader<ilc::ActuatorCommand> plant_in(plant, topic::kCommand, profile::kRecorderReader,
                                        ReaderMode::Queue);
  Reader<ilc::ActuatorCommand> eavesdrop(stranger, topic::kCommand, profile::kRecorderReader,
                                         ReaderMode::Queue);
  Writer<ilc::ActuatorCommand> inject(stranger, topic::kCommand, profile::kLoopWriter);

  // The authenticated pair matches (PKI-DH handshake, then the encrypted endpoint discovery).
  ASSERT_TRUE(real.wait_for_matched(1, 20s)) << "controller and plant never matched";
  ASSERT_TRUE(plant_in.wait_for_matched(1, 5s));
  ASSERT_TRUE(sendUntilReceived(real, plant_in, 20, 10s, [](std::uint32_t t) {
    return command(t, 1.0);
  })) << "got " << plant_in.received();

  for (std::uint32_t t = 0; t < 20; ++t) inject.write(command(1000 + t, 9.0));
  std::this_thread::sleep_for(2s);  // long enough for discovery and delivery had they matched
  // The stranger's reader and writer see each other (one participant); nothing else.
  EXPECT_EQ(real.matched(), 1u) << "the stranger's reader matched the controller";
  EXPECT_EQ(plant_in.matched(), 1u) << "the stranger's writer matched the plant";
  EXPECT_LE(eavesdrop.matched(), 1u);
  EXPECT_LE(inject.matched(), 1u);
  std::uint64_t overheard = 0;
  while (std::optional<ilc::ActuatorCommand> c = eavesdrop.try_pop()) {
    if (c->index() < 1000) ++overheard;
  }
  EXPECT_EQ(overheard, 0u) << "the stranger read the controller's commands";
  std::uint64_t injected = 0;
  while (std::optional<ilc::ActuatorCommand> c = plant_in.try_pop()) {
    if (c->index() >= 1000) ++injected;
  }
  EXPECT_EQ(injected, 0u) << "a stranger's command reached the plant";
}

// A valid identity whose permissions do not include publishing flexarm/command (the monitor's:
// subscribe only) cannot create the writer: Fast DDS 2.9's check_create_datawriter refuses and
// create_datawriter returns null, which Writer<T> reports. The same identity may read commands.
TEST(Security, IdentityWithoutPermissionCannotWriteCommands) {
  constexpr int kDomain = 186;
  DdsParticipant controller(options(kDomain, "sec-controller", "controller"));
  DdsParticipant monitor(options(kDomain, "sec-monitor", "monitor"));
  DdsParticipant estimator(options(kDomain, "sec-estimator", "estimator"));

  for (DdsParticipant* p : {&monitor, &estimator}) {
    try {
      Writer<ilc::ActuatorCommand> w(*p, topic::kCommand, profile::kLoopWriter);
      ADD_FAILURE() << "a writer on flexarm/command was created without permission";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("flexarm/command"), std::string::npos) << e.what();
    }
  }
  // Reading is granted to the monitor: it gets the controller's commands.
  Writer<ilc::ActuatorCommand> real(controller, topic::kCommand, profile::kLoopWriter);
  Reader<ilc::ActuatorCommand> watch(monitor, topic::kCommand, profile::kRecorderReader,
                                     ReaderMode::Queue);
  ASSERT_TRUE(real.wait_for_matched(1, 20s));
  ASSERT_TRUE(watch.wait_for_matched(1, 20s));
  EXPECT_TRUE(sendUntilReceived(real, watch, 5, 10s, [](std::uint32_t t) {
    return command(t, 0.5);
  })) << "got " << watch.received();
  // And the controller may not read what it does not subscribe to (flexarm/estimate_trial).
  EXPECT_THROW(Reader<ilc::EstimateTrial>(controller, topic::kEstimateTrial,
                                          profile::kTrialReader, ReaderMode::Queue),
               std::runtime_error);
}

// A copy of the directory with one byte of a signed document changed.
fs::path tampered(const std::string& name, const std::string& file, const std::string& from,
                  const std::string& to) {
  const fs::path dir = securityDir().string() + "_" + name;
  fs::remove_all(dir);
  fs::copy(securityDir(), dir, fs::copy_options::recursive);
  const fs::path p = dir / file;
  std::ifstream in(p, std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from << " not in " << p;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  std::ofstream(p, std::ios::binary | std::ios::trunc) << text;
  return dir;
}

// One byte of the signed permissions changed (the controller granted flexarm/commanD instead
// of flexarm/command would not help an attacker; any change breaks the signature): the
// participant is not created and the message names the file and what is wrong.
TEST(Security, TamperedPermissionsFailToLoadNamingTheFile) {
  constexpr int kDomain = 187;
  const fs::path dir =
      tampered("permissions", "permissions/estimator.smime", "flexarm/sensor", "flexarm/senso_");
  const std::string file = (dir / "permissions/estimator.smime").string();
  try {
    DdsParticipant p(options(kDomain, "sec-tampered", "estimator", dir));
    ADD_FAILURE() << "a participant was created with tampered permissions";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(file), std::string::npos) << what;
    EXPECT_NE(what.find("permissions file"), std::string::npos) << what;
    EXPECT_NE(what.find("does not verify"), std::string::npos) << what;
  }
  const fs::path gov = tampered("governance", "governance.smime", "ENCRYPT", "ENCRYPS");
  try {
    DdsParticipant p(options(kDomain, "sec-tampered", "estimator", gov));
    ADD_FAILURE() << "a participant was created with a tampered governance";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find((gov / "governance.smime").string()), std::string::npos)
        << e.what();
  }

  // Fast DDS itself refuses the same file when handed it directly (without the check above):
  // create_participant returns null.
  auto* factory = eprosima::fastdds::dds::DomainParticipantFactory::get_instance();
  eprosima::fastdds::dds::DomainParticipantQos qos = factory->get_default_participant_qos();
  const SecurityFiles f = security_files(dir.string(), "estimator");
  auto& props = qos.properties().properties();
  props.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", "file://" + f.ca);
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", "file://" + f.certificate);
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", "file://" + f.private_key);
  props.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca", "file://" + f.ca);
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.governance",
                     "file://" + f.governance);
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions",
                     "file://" + f.permissions);
  eprosima::fastdds::dds::DomainParticipant* raw = factory->create_participant(kDomain, qos);
  EXPECT_EQ(raw, nullptr) << "Fast DDS accepted tampered permissions";
  if (raw != nullptr) factory->delete_participant(raw);

  // The untouched directory works with the same identity.
  EXPECT_NO_THROW(DdsParticipant(options(kDomain, "sec-good", "estimator")));
}

// The recorder may read every topic of this version, and a directory made for fewer topics
// (by an older version) is refused with status 3 until it is made anew with --force.
TEST(Security, SecureInitCoversEveryTopicAndRefusesAnOlderDirectory) {
  const auto read = [](const fs::path& p) {
    std::ifstream in(p);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  };
  const std::string recorder = read(securityDir() / "permissions" / "recorder.smime");
  for (const TopicSpec& spec : all_topics())
    EXPECT_NE(recorder.find("<topic>" + std::string(spec.name) + "</topic>"), std::string::npos)
        << spec.name;

  const fs::path old = fs::path(::testing::TempDir()) /
                       ("flexarm_security_old_" + std::to_string(::getpid()));
  fs::remove_all(old);
  fs::copy(securityDir(), old, fs::copy_options::recursive);
  const fs::path permissions = old / "permissions" / "recorder.smime";
  std::string text = read(permissions);
  const std::string topic = "<topic>flexarm/command_trial</topic>";
  text.erase(text.find(topic), topic.size());
  std::ofstream(permissions) << text;
  const std::string init =
      std::string(FLEXARM_SOURCE_DIR "/tools/security/secure_init.sh --dir ") + old.string();
  const fs::path err = old.string() + ".err";
  const int status = std::system((init + " > /dev/null 2> " + err.string()).c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 3);
  EXPECT_NE(read(err).find("flexarm/command_trial"), std::string::npos) << read(err);
  EXPECT_EQ(std::system((init + " --force > /dev/null").c_str()), 0);
  EXPECT_NE(read(permissions).find(topic), std::string::npos);
  fs::remove_all(old);
  fs::remove(err);
}

TEST(Security, MissingIdentityIsNamed) {
  try {
    DdsParticipant p(options(187, "sec-nobody", "nobody"));
    ADD_FAILURE() << "created";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("identities/nobody.cert.pem"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace flexarm::dds
