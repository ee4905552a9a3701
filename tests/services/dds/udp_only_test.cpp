// A participant without shared memory (the UDP-only loopback profile of flexarm-run --capture,
// or DdsOptions::shared_memory = false) says so, and its writers and readers have data-sharing
// off: everything it sends is a UDP datagram, which a capture on lo sees. A participant with
// shared memory keeps the profiles' data-sharing. Domain 173.
#include <gtest/gtest.h>

#include <chrono>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <string>

#include "dds/participant.hpp"
#include "dds/reader.hpp"
#include "dds/topics.hpp"
#include "dds/writer.hpp"
#include "flexarm_idl/flexarm.h"
#include "test_environment.hpp"

namespace {

namespace fdds = eprosima::fastdds::dds;
using flexarm::dds::DdsOptions;
using flexarm::dds::DdsParticipant;

DdsOptions options(std::string_view profile) {
  DdsOptions o;
  o.domain_id = flexarm::dds::testing::test_domain();
  o.profile_file = flexarm::dds::testing::test_profiles();
  o.participant_profile = std::string(profile);
  return o;
}

fdds::DataSharingKind writerDataSharing(DdsParticipant& p, const std::string& topic) {
  fdds::DataWriter* w = p.publisher().lookup_datawriter(topic);
  EXPECT_NE(w, nullptr) << topic;
  return w != nullptr ? w->get_qos().data_sharing().kind() : fdds::DataSharingKind::ON;
}

fdds::DataSharingKind readerDataSharing(DdsParticipant& p, const std::string& topic) {
  fdds::DataReader* r = p.subscriber().lookup_datareader(topic);
  EXPECT_NE(r, nullptr) << topic;
  return r != nullptr ? r->get_qos().data_sharing().kind() : fdds::DataSharingKind::ON;
}

TEST(UdpOnly, TheUdpLoopbackProfileHasNoSharedMemoryAndNoDataSharing) {
  DdsParticipant a(options(flexarm::dds::profile::kParticipantUdpLoopback));
  DdsParticipant b(options(flexarm::dds::profile::kParticipantUdpLoopback));
  EXPECT_FALSE(a.shared_memory());
  const std::string topic = "udp_only_test/sensor";
  // Profiles that leave data-sharing to Fast DDS (AUTO, which a plain unkeyed type such as
  // SensorSample would get between two participants of one host).
  flexarm::dds::Writer<ilc::SensorSample> writer(a, topic, "trial_record_writer");
  flexarm::dds::Reader<ilc::SensorSample> reader(b, topic, "trial_reader",
                                                 flexarm::dds::ReaderMode::Queue);
  EXPECT_EQ(writerDataSharing(a, topic), fdds::DataSharingKind::OFF);
  EXPECT_EQ(readerDataSharing(b, topic), fdds::DataSharingKind::OFF);
  ASSERT_TRUE(reader.wait_for_matched(1, std::chrono::seconds(10)));
  ilc::SensorSample s;
  s.index(42);
  ASSERT_TRUE(writer.write(s));
  ASSERT_TRUE(reader.wait(std::chrono::seconds(5)));
  EXPECT_EQ(reader.try_pop()->index(), 42u);
}

TEST(UdpOnly, UdpOnlyOptionTakesSharedMemoryAndDataSharingOut) {
  DdsOptions o = options(flexarm::dds::profile::kParticipantLoopback);
  o.shared_memory = false;
  DdsParticipant p(o);
  EXPECT_FALSE(p.shared_memory());
  flexarm::dds::Writer<ilc::SensorSample> writer(p, "udp_only_test/option", "trial_record_writer");
  EXPECT_EQ(writerDataSharing(p, "udp_only_test/option"), fdds::DataSharingKind::OFF);
}

TEST(UdpOnly, SharedMemoryKeepsTheProfilesDataSharing) {
  DdsParticipant p(options(flexarm::dds::profile::kParticipantLoopback));
  EXPECT_TRUE(p.shared_memory());
  flexarm::dds::Writer<ilc::SensorSample> writer(p, "udp_only_test/shm", "trial_record_writer");
  EXPECT_EQ(writerDataSharing(p, "udp_only_test/shm"), fdds::DataSharingKind::AUTO);
}

}  // namespace
