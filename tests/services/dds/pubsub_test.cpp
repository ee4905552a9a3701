// Writers and readers of flexarm_dds over the loopback participant profile on the test's own
// domain: delivery on loop topics, transient-local late joining on trial topics (in-process
// and from a second process), that every writer profile matches the reader profiles it is
// used with, and the errors of the API.
//
// The executable doubles as the second process: `pubsub_test --child-trial-writer TOPIC`
// publishes two large PlantTrials, reports its peak RSS on stdout and exits at end of stdin.
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "dds/participant.hpp"
#include "dds/reader.hpp"
#include "dds/topics.hpp"
#include "dds/writer.hpp"
#include "test_environment.hpp"

extern char** environ;

namespace flexarm::dds {
namespace {

using namespace std::chrono_literals;
using testing::loopback_options;
using testing::test_topic;

constexpr auto kMatchTimeout = 5s;
constexpr auto kDataTimeout = 5s;

// Polls `done` every 10 ms until it holds or `timeout` passes; returns its last value.
bool eventually(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() >= deadline) {
      return done();
    }
    std::this_thread::sleep_for(10ms);
  }
  return true;
}

// Collects queued samples until `count` are held or the reader stays silent past `timeout`.
template <class T>
std::vector<T> collect(Reader<T>& reader, std::size_t count, std::chrono::milliseconds timeout) {
  std::vector<T> out;
  while (out.size() < count && reader.wait(timeout)) {
    for (T& sample : reader.drain()) {
      out.push_back(std::move(sample));
    }
  }
  return out;
}

ilc::SensorSample sensor_sample(std::uint32_t index) {
  ilc::SensorSample s;
  s.plant_id(1);
  s.trial(4);
  s.index(index);
  s.stamp_ns(1'000'000ULL * index);
  s.theta_m(0.001 * index);
  return s;
}

ilc::PlantTrial plant_trial(std::uint32_t plant, std::int32_t trial, std::size_t samples) {
  ilc::PlantTrial t;
  t.plant_id(plant);
  t.trial(trial);
  t.outcome(ilc::TRIAL_COMPLETED);
  t.start_ns(10);
  t.end_ns(20);
  t.theta_m().assign(samples, 1.0 + plant);
  t.arm_acc().assign(samples, 2.0 + trial);
  t.theta_a_encoder().assign(samples, -3.0);
  t.u().assign(samples > 0 ? samples - 1 : 0, 0.5);
  if (samples > 0) {
    t.theta_m().back() = 1000.0 * plant + trial;  // identifies the sample at its far end
  }
  return t;
}

long status_kb(const char* field) {
  std::ifstream status("/proc/self/status");
  const std::string key = std::string(field) + ":";
  for (std::string line; std::getline(status, line);) {
    if (line.rfind(key, 0) == 0) {
      return std::stol(line.substr(key.size()));
    }
  }
  return -1;
}

// ---------------------------------------------------------------------------------------------
// Matching of the profiles.

template <class T>
void expect_profiles_match(DdsParticipant& writer_side, DdsParticipant& reader_side,
                           const std::string& topic, std::string_view writer_profile,
                           std::string_view reader_profile) {
  SCOPED_TRACE(topic + ": " + std::string(writer_profile) + " -> " + std::string(reader_profile));
  Writer<T> writer(writer_side, topic, writer_profile);
  Reader<T> reader(reader_side, topic, reader_profile, ReaderMode::Queue);
  EXPECT_TRUE(writer.wait_for_matched(1, kMatchTimeout));
  EXPECT_TRUE(reader.wait_for_matched(1, kMatchTimeout));
  EXPECT_EQ(writer.incompatible_qos(), 0u);
  EXPECT_EQ(reader.incompatible_qos(), 0u);
}

TEST(PubSub, LoopWriterMatchesLoopAndRecorderReaders) {
  DdsParticipant a(loopback_options("writer"));
  DdsParticipant b(loopback_options("reader"));
  const std::string topic = test_topic("sensor");
  Writer<ilc::SensorSample> writer(a, topic, profile::kLoopWriter);
  Reader<ilc::SensorSample> loop(b, topic, profile::kLoopReader, ReaderMode::Latest);
  Reader<ilc::SensorSample> recorder(b, topic, profile::kRecorderReader, ReaderMode::Queue);

  EXPECT_TRUE(writer.wait_for_matched(2, kMatchTimeout));
  EXPECT_TRUE(loop.wait_for_matched(1, kMatchTimeout));
  EXPECT_TRUE(recorder.wait_for_matched(1, kMatchTimeout));
  EXPECT_EQ(writer.incompatible_qos(), 0u);
  EXPECT_EQ(loop.incompatible_qos(), 0u);
  EXPECT_EQ(recorder.incompatible_qos(), 0u);
}

// The control for the test above: the pitfall it guards against is real. A volatile writer
// never matches a transient-local reader (loop_writer is volatile, trial_reader is not).
TEST(PubSub, VolatileWriterNeverMatchesTransientLocalReader) {
  DdsParticipant a(loopback_options("writer"));
  DdsParticipant b(loopback_options("reader"));
  const std::string topic = test_topic("sensor");
  Writer<ilc::SensorSample> writer(a, topic, profile::kLoopWriter);
  Reader<ilc::SensorSample> reliable(b, topic, profile::kTrialReader, ReaderMode::Queue);

  EXPECT_TRUE(eventually([&] { return reliable.incompatible_qos() > 0; }, kMatchTimeout));
  EXPECT_TRUE(eventually([&] { return writer.incompatible_qos() > 0; }, kMatchTimeout));
  EXPECT_EQ(reliable.matched(), 0u);
  EXPECT_EQ(writer.matched(), 0u);
}

// The table's profiles for one topic; loop topics are also read by the recorder.
template <class T>
void expect_topic_matches(DdsParticipant& a, DdsParticipant& b, const TopicSpec& spec) {
  const std::string name(spec.name);
  expect_profiles_match<T>(a, b, name, spec.writer_profile, spec.reader_profile);
  if (spec.writer_profile == profile::kLoopWriter) {
    expect_profiles_match<T>(a, b, name, spec.writer_profile, profile::kRecorderReader);
  }
}

TEST(PubSub, EveryTopicOfTheTableMatchesItsReaders) {
  DdsParticipant a(loopback_options("writer"));
  DdsParticipant b(loopback_options("reader"));
  std::size_t checked = 0;
  for (const TopicSpec& spec : all_topics()) {
    const std::string_view type = spec.type_name;
    if (type == IdlType<ilc::SensorSample>::kTypeName) {
      expect_topic_matches<ilc::SensorSample>(a, b, spec);
    } else if (type == IdlType<ilc::ActuatorCommand>::kTypeName) {
      expect_topic_matches<ilc::ActuatorCommand>(a, b, spec);
    } else if (type == IdlType<ilc::ArmAngleEstimate>::kTypeName) {
      expect_topic_matches<ilc::ArmAngleEstimate>(a, b, spec);
    } else if (type == IdlType<ilc::IlcInput>::kTypeName) {
      expect_topic_matches<ilc::IlcInput>(a, b, spec);
    } else if (type == IdlType<ilc::PlantTrial>::kTypeName) {
      expect_topic_matches<ilc::PlantTrial>(a, b, spec);
    } else if (type == IdlType<ilc::EstimateTrial>::kTypeName) {
      expect_topic_matches<ilc::EstimateTrial>(a, b, spec);
    } else if (type == IdlType<ilc::CommandTrial>::kTypeName) {
      expect_topic_matches<ilc::CommandTrial>(a, b, spec);
    } else if (type == IdlType<ilc::TrialControl>::kTypeName) {
      expect_topic_matches<ilc::TrialControl>(a, b, spec);
    } else if (type == IdlType<ilc::TrialState>::kTypeName) {
      expect_topic_matches<ilc::TrialState>(a, b, spec);
    } else if (type == IdlType<ilc::ServiceStatus>::kTypeName) {
      expect_topic_matches<ilc::ServiceStatus>(a, b, spec);
    } else if (type == IdlType<ilc::PlantDiagnostics>::kTypeName) {
      expect_topic_matches<ilc::PlantDiagnostics>(a, b, spec);
    } else {
      ADD_FAILURE() << "topic " << spec.name << " has unknown type " << type;
      continue;
    }
    ++checked;
  }
  EXPECT_EQ(checked, kTopicCount);
}

// The XML says what topics.hpp and the comments in flexarm.xml promise.
TEST(PubSub, ProfilesCarryTheDocumentedQos) {
  namespace fdds = eprosima::fastdds::dds;
  DdsParticipant p(loopback_options("qos"));
  const auto writer_qos = [&](std::string_view name) {
    fdds::DataWriterQos qos;
    EXPECT_EQ(p.publisher().get_datawriter_qos_from_profile(std::string(name), qos),
              ReturnCode_t::RETCODE_OK)
        << name;
    return qos;
  };
  const auto reader_qos = [&](std::string_view name) {
    fdds::DataReaderQos qos;
    EXPECT_EQ(p.subscriber().get_datareader_qos_from_profile(std::string(name), qos),
              ReturnCode_t::RETCODE_OK)
        << name;
    return qos;
  };
  const auto realloc = eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;

  const fdds::DataWriterQos loop_w = writer_qos(profile::kLoopWriter);
  EXPECT_EQ(loop_w.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(loop_w.durability().kind, fdds::VOLATILE_DURABILITY_QOS);
  EXPECT_EQ(loop_w.history().kind, fdds::KEEP_LAST_HISTORY_QOS);
  EXPECT_EQ(loop_w.history().depth, 256);
  const fdds::DataReaderQos loop_r = reader_qos(profile::kLoopReader);
  EXPECT_EQ(loop_r.reliability().kind, fdds::BEST_EFFORT_RELIABILITY_QOS);
  EXPECT_EQ(loop_r.history().depth, 32);
  EXPECT_EQ(loop_r.data_sharing().kind(), fdds::OFF);  // shared-memory transport instead
  const fdds::DataReaderQos recorder = reader_qos(profile::kRecorderReader);
  // Best effort: a recorder that falls behind loses live samples (the trial records fill
  // them in) instead of drawing repairs from every writer while it cannot keep up.
  EXPECT_EQ(recorder.reliability().kind, fdds::BEST_EFFORT_RELIABILITY_QOS);
  EXPECT_EQ(recorder.history().depth, 4096);
  EXPECT_EQ(recorder.resource_limits().max_samples, 4096);
  EXPECT_EQ(recorder.data_sharing().kind(), fdds::OFF);

  const fdds::DataWriterQos trial_w = writer_qos(profile::kTrialWriter);
  EXPECT_EQ(trial_w.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(trial_w.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(trial_w.history().kind, fdds::KEEP_LAST_HISTORY_QOS);
  EXPECT_EQ(trial_w.history().depth, 1);
  EXPECT_EQ(trial_w.resource_limits().allocated_samples, 2);
  EXPECT_EQ(trial_w.resource_limits().max_samples, 64);  // one learner, up to 64 plants
  EXPECT_EQ(trial_w.resource_limits().max_instances, 64);
  EXPECT_EQ(trial_w.endpoint().history_memory_policy, realloc);
  EXPECT_EQ(trial_w.reliable_writer_qos().times.heartbeatPeriod,
            eprosima::fastrtps::Duration_t(0, 100'000'000));
  EXPECT_EQ(trial_w.publish_mode().kind, fdds::ASYNCHRONOUS_PUBLISH_MODE);
  const fdds::DataReaderQos trial_r = reader_qos(profile::kTrialReader);
  EXPECT_EQ(trial_r.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(trial_r.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(trial_r.history().depth, 1);
  EXPECT_EQ(trial_r.resource_limits().allocated_samples, 2);
  EXPECT_EQ(trial_r.endpoint().history_memory_policy, realloc);

  const fdds::DataWriterQos control_w = writer_qos(profile::kControlWriter);
  EXPECT_EQ(control_w.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(control_w.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(control_w.history().depth, 32);
  EXPECT_EQ(control_w.reliable_writer_qos().times.heartbeatPeriod,
            eprosima::fastrtps::Duration_t(0, 100'000'000));
  EXPECT_EQ(reader_qos(profile::kControlReader).history().depth, 32);

  const fdds::DataWriterQos status_w = writer_qos(profile::kStatusWriter);
  EXPECT_EQ(status_w.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(status_w.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(status_w.history().depth, 1);
  EXPECT_EQ(reader_qos(profile::kStatusReader).reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
}

// The participant profiles as loaded: the loopback one has no multicast locator anywhere and
// only 127.0.0.1 addresses; both use SHM + UDPv4 and no built-in transports.
TEST(PubSub, ParticipantProfilesAreAsDocumented) {
  namespace fdds = eprosima::fastdds::dds;
  using eprosima::fastrtps::rtps::IPLocator;
  using eprosima::fastrtps::rtps::Locator_t;
  DdsParticipant loaded(loopback_options("profiles"));  // loads the file
  auto* factory = fdds::DomainParticipantFactory::get_instance();

  fdds::DomainParticipantQos loopback;
  ASSERT_EQ(factory->get_participant_qos_from_profile(std::string(profile::kParticipantLoopback),
                                                      loopback),
            ReturnCode_t::RETCODE_OK);
  EXPECT_FALSE(loopback.transport().use_builtin_transports);
  EXPECT_EQ(loopback.transport().user_transports.size(), 2u);
  const auto& builtin = loopback.wire_protocol().builtin;
  EXPECT_TRUE(builtin.metatrafficMulticastLocatorList.empty());
  EXPECT_TRUE(loopback.wire_protocol().default_multicast_locator_list.empty());
  ASSERT_FALSE(builtin.metatrafficUnicastLocatorList.empty());
  ASSERT_FALSE(builtin.initialPeersList.empty());
  for (const Locator_t& locator : builtin.metatrafficUnicastLocatorList) {
    EXPECT_EQ(IPLocator::toIPv4string(locator), "127.0.0.1");
  }
  for (const Locator_t& locator : builtin.initialPeersList) {
    EXPECT_EQ(IPLocator::toIPv4string(locator), "127.0.0.1");
  }
  EXPECT_EQ(builtin.discovery_config.leaseDuration, eprosima::fastrtps::Duration_t(10, 0));

  fdds::DomainParticipantQos deployed;
  ASSERT_EQ(factory->get_participant_qos_from_profile(std::string(profile::kParticipant), deployed),
            ReturnCode_t::RETCODE_OK);
  EXPECT_FALSE(deployed.transport().use_builtin_transports);
  EXPECT_EQ(deployed.transport().user_transports.size(), 2u);

  // Every UDPv4 transport asks for a 4 MiB receive buffer (the kernel caps it at
  // net.core.rmem_max): the recorder's socket takes every rig's live samples.
  int udp = 0;
  for (const auto* qos : {&loopback, &deployed}) {
    for (const auto& descriptor : qos->transport().user_transports) {
      const auto* d =
          dynamic_cast<const eprosima::fastdds::rtps::UDPv4TransportDescriptor*>(descriptor.get());
      if (d == nullptr) continue;
      ++udp;
      EXPECT_EQ(d->receiveBufferSize, 4u * 1024 * 1024);
    }
  }
  EXPECT_EQ(udp, 2);
}

// ---------------------------------------------------------------------------------------------
// Delivery.

TEST(PubSub, ThousandSensorSamplesArriveInOrder) {
  DdsParticipant a(loopback_options("plant"));
  DdsParticipant b(loopback_options("controller"));
  const std::string topic = test_topic("sensor");
  Writer<ilc::SensorSample> writer(a, topic, profile::kLoopWriter);
  Reader<ilc::SensorSample> loop(b, topic, profile::kLoopReader, ReaderMode::Queue);
  Reader<ilc::SensorSample> recorder(b, topic, profile::kRecorderReader, ReaderMode::Queue);
  ASSERT_TRUE(writer.wait_for_matched(2, kMatchTimeout));
  ASSERT_TRUE(loop.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(recorder.wait_for_matched(1, kMatchTimeout));

  constexpr std::uint32_t kSamples = 1000;
  for (std::uint32_t i = 0; i < kSamples; ++i) {
    ASSERT_TRUE(writer.write(sensor_sample(i)));
    if (i % 50 == 49) {
      std::this_thread::sleep_for(1ms);  // a control loop's pace, in bursts
    }
  }

  for (Reader<ilc::SensorSample>* reader : {&loop, &recorder}) {
    SCOPED_TRACE(reader == &loop ? "loop_reader" : "recorder_reader");
    const std::vector<ilc::SensorSample> got = collect(*reader, kSamples, 500ms);
    // Best effort may lose samples, but on one host nearly all arrive.
    RecordProperty(reader == &loop ? "loop_received" : "recorder_received",
                   static_cast<int>(got.size()));
    EXPECT_GE(got.size(), kSamples * 9 / 10);
    EXPECT_LE(got.size(), kSamples);
    for (std::size_t k = 1; k < got.size(); ++k) {
      ASSERT_LT(got[k - 1].index(), got[k].index()) << "out of order or duplicated at " << k;
    }
    for (const ilc::SensorSample& s : got) {
      ASSERT_EQ(s, sensor_sample(s.index()));
    }
  }
}

// drain_with_writers names the participant of each sample's writer: the same for two writers
// of one participant, another for a second participant; the samples are those drain() would
// give, in order. (The recorder tells two rigs with one plant id apart by it.)
TEST(PubSub, DrainWithWritersNamesEachSamplesParticipant) {
  DdsParticipant a(loopback_options("plant_a"));
  DdsParticipant b(loopback_options("plant_b"));
  DdsParticipant r(loopback_options("recorder"));
  const std::string topic = test_topic("status_writers");
  Writer<ilc::ServiceStatus> a1(a, topic, profile::kStatusWriter);
  Writer<ilc::ServiceStatus> a2(a, topic, profile::kStatusWriter);
  Writer<ilc::ServiceStatus> b1(b, topic, profile::kStatusWriter);
  Reader<ilc::ServiceStatus> reader(r, topic, profile::kStatusReader, ReaderMode::Queue);
  ASSERT_TRUE(reader.wait_for_matched(3, kMatchTimeout));
  ASSERT_TRUE(a1.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(a2.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(b1.wait_for_matched(1, kMatchTimeout));
  auto status = [](std::uint32_t plant, std::int32_t ready) {
    ilc::ServiceStatus s;
    s.role(ilc::ROLE_PLANT);
    s.plant_id(plant);
    s.ready_trial(ready);
    return s;
  };
  const auto realtime_ns = [] {
    return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                          std::chrono::system_clock::now().time_since_epoch())
                                          .count());
  };
  const std::uint64_t before_ns = realtime_ns();
  ASSERT_TRUE(a1.write(status(0, 1)));
  ASSERT_TRUE(eventually([&] { return reader.available() == 1; }, kDataTimeout));
  ASSERT_TRUE(a2.write(status(1, 2)));
  ASSERT_TRUE(eventually([&] { return reader.available() == 2; }, kDataTimeout));
  ASSERT_TRUE(b1.write(status(2, 3)));
  ASSERT_TRUE(eventually([&] { return reader.available() == 3; }, kDataTimeout));
  const std::vector<FromWriter<ilc::ServiceStatus>> got = reader.drain_with_writers();
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0].sample.plant_id(), 0u);
  EXPECT_EQ(got[1].sample.plant_id(), 1u);
  EXPECT_EQ(got[2].sample.plant_id(), 2u);
  EXPECT_EQ(got[0].writer, got[1].writer) << "two writers of one participant";
  EXPECT_NE(got[0].writer, got[2].writer) << "another participant";
  EXPECT_EQ(got[0].writer.text().size(), 12u * 3 - 1) << got[0].writer.text();  // "xx." x 12
  EXPECT_NE(got[0].writer.text(), got[2].writer.text());
  EXPECT_EQ(reader.available(), 0u);
  // The times: source timestamps (the writer's realtime clock, one host here) in write order,
  // each sample taken after it was written, all within the test's realtime window.
  const std::uint64_t after_ns = realtime_ns();
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_GE(got[i].source_timestamp_ns, before_ns) << i;
    EXPECT_LE(got[i].source_timestamp_ns, got[i].reception_ns) << i;
    EXPECT_LE(got[i].reception_ns, after_ns) << i;
    if (i > 0) {
      EXPECT_GE(got[i].source_timestamp_ns, got[i - 1].reception_ns) << i;
    }
  }
  // Mixed with drain(): whatever is left is drained with its writer, nothing is shifted.
  ASSERT_TRUE(b1.write(status(5, 0)));
  ASSERT_TRUE(eventually([&] { return reader.available() == 1; }, kDataTimeout));
  ASSERT_TRUE(a1.write(status(6, 0)));
  ASSERT_TRUE(eventually([&] { return reader.available() == 2; }, kDataTimeout));
  ASSERT_TRUE(reader.try_pop());
  const std::vector<FromWriter<ilc::ServiceStatus>> rest = reader.drain_with_writers();
  ASSERT_EQ(rest.size(), 1u);
  EXPECT_EQ(rest[0].writer, got[0].writer) << "the writer of the sample, not of the one popped";
}

// DdsOptions::share: the nodes of a process that serves several rigs are one participant, each
// with its own partitions; a partition still keeps another rig's samples away.
TEST(PubSub, SharedParticipantsAreOneParticipantAndKeepTheirPartitions) {
  DdsOptions rig1 = loopback_options("shared");
  rig1.share = true;
  rig1.partitions = {"plant-1"};
  DdsOptions rig2 = rig1;
  rig2.partitions = {"plant-2"};
  DdsParticipant a(rig1);
  DdsParticipant b(rig2);
  DdsParticipant other(loopback_options("not_shared"));
  EXPECT_EQ(&a.native(), &b.native()) << "one DomainParticipant for both";
  EXPECT_NE(&a.native(), &other.native());
  EXPECT_NE(&a.publisher(), &b.publisher()) << "each its own publisher (its partitions)";
  EXPECT_NE(&a.subscriber(), &b.subscriber());

  DdsOptions loop1 = loopback_options("loop_side");
  loop1.partitions = {"plant-1"};
  DdsParticipant writer_side(loop1);
  const std::string topic = test_topic("sensor");
  Reader<ilc::SensorSample> reader1(a, topic, profile::kLoopReader, ReaderMode::Queue);
  Reader<ilc::SensorSample> reader2(b, topic, profile::kLoopReader, ReaderMode::Queue);
  Writer<ilc::SensorSample> writer(writer_side, topic, profile::kLoopWriter);
  ASSERT_TRUE(reader1.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(writer.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(writer.write(sensor_sample(7)));
  const std::vector<ilc::SensorSample> got = collect(reader1, 1, kDataTimeout);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].index(), 7u);
  std::this_thread::sleep_for(200ms);
  EXPECT_EQ(reader2.matched(), 0u) << "partition plant-2 does not match plant-1's writer";
  EXPECT_EQ(reader2.available(), 0u);

  // The shared participant lives on as long as any of its shares does.
  const std::uint64_t before = reader1.received();
  { DdsParticipant gone(rig2); }
  ASSERT_TRUE(writer.write(sensor_sample(8)));
  EXPECT_EQ(collect(reader1, 1, kDataTimeout).size(), 1u);
  EXPECT_EQ(reader1.received(), before + 1);
}

// DdsOptions::shm_segment_size: the shared-memory segment of a participant that writes for many
// rigs is at least that large; a smaller request leaves the profile's 4 MiB.
TEST(PubSub, SharedMemorySegmentGrowsToWhatIsAskedAndNeverShrinks) {
  const auto segment = [](const DdsParticipant& p) -> std::uint32_t {
    for (const auto& d : p.native().get_qos().transport().user_transports)
      if (auto shm =
              std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(d))
        return shm->segment_size();
    return 0;
  };
  DdsParticipant plain(loopback_options("plain"));
  EXPECT_EQ(segment(plain), 4u << 20) << "the profile's flexarm_shm";
  DdsOptions big = loopback_options("big");
  big.shm_segment_size = 16u << 20;
  DdsParticipant large(big);
  EXPECT_EQ(segment(large), 16u << 20);
  DdsOptions small = loopback_options("small");
  small.shm_segment_size = 1u << 20;
  DdsParticipant kept(small);
  EXPECT_EQ(segment(kept), 4u << 20);
  // The two still talk (the segment is the writer's own).
  const std::string topic = test_topic("sensor");
  Writer<ilc::SensorSample> writer(large, topic, profile::kLoopWriter);
  Reader<ilc::SensorSample> reader(plain, topic, profile::kLoopReader, ReaderMode::Queue);
  ASSERT_TRUE(writer.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(writer.write(sensor_sample(3)));
  EXPECT_EQ(collect(reader, 1, kDataTimeout).size(), 1u);
}

TEST(PubSub, LatestModeKeepsOnlyTheNewestSample) {
  DdsParticipant a(loopback_options("plant"));
  DdsParticipant b(loopback_options("controller"));
  const std::string topic = test_topic("sensor");
  Writer<ilc::SensorSample> writer(a, topic, profile::kLoopWriter);
  Reader<ilc::SensorSample> latest(b, topic, profile::kLoopReader, ReaderMode::Latest);
  // Both sides: a best-effort reader drops samples of a writer it has not matched yet, even
  // when the writer already reports the match.
  ASSERT_TRUE(writer.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(latest.wait_for_matched(1, kMatchTimeout));

  for (std::uint32_t i = 0; i < 10; ++i) {
    ASSERT_TRUE(writer.write(sensor_sample(i)));
  }
  // The last sample may only be lost, never reordered before an earlier one.
  ASSERT_TRUE(eventually([&] { return latest.received() >= 10; }, kDataTimeout))
      << "received " << latest.received();
  EXPECT_EQ(latest.available(), 1u);
  const std::optional<ilc::SensorSample> newest = latest.try_pop();
  ASSERT_TRUE(newest.has_value());
  EXPECT_EQ(newest->index(), 9u);
  EXPECT_FALSE(latest.try_pop().has_value());
  EXPECT_TRUE(latest.drain().empty());
}

TEST(PubSub, LateTrialReaderGetsTheLastTrialOfEachPlant) {
  DdsParticipant plant(loopback_options("plant"));
  const std::string topic = test_topic("plant_trial");
  Writer<ilc::PlantTrial> writer(plant, topic, profile::kTrialWriter);
  ASSERT_TRUE(writer.write(plant_trial(0, 1, 375)));
  ASSERT_TRUE(writer.write(plant_trial(0, 2, 375)));  // replaces trial 1 of plant 0
  ASSERT_TRUE(writer.write(plant_trial(1, 5, 375)));

  // Joins after all writes.
  DdsParticipant learner(loopback_options("learner"));
  Reader<ilc::PlantTrial> reader(learner, topic, profile::kTrialReader, ReaderMode::Queue);
  std::vector<ilc::PlantTrial> got = collect(reader, 2, kDataTimeout);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_FALSE(reader.wait(300ms)) << "more than the last trial per plant arrived";

  std::sort(got.begin(), got.end(),
            [](const auto& x, const auto& y) { return x.plant_id() < y.plant_id(); });
  EXPECT_EQ(got[0], plant_trial(0, 2, 375));
  EXPECT_EQ(got[1], plant_trial(1, 5, 375));
}

TEST(PubSub, InvalidSamplesFromDisposeAreSkipped) {
  DdsParticipant a(loopback_options("supervisor"));
  DdsParticipant b(loopback_options("plant"));
  const std::string topic = test_topic("trial_control");
  // A raw DataWriter: Writer<T> has no dispose.
  eprosima::fastdds::dds::DataWriter* raw = a.publisher().create_datawriter_with_profile(
      &a.topic<ilc::TrialControl>(topic), std::string(profile::kControlWriter));
  ASSERT_NE(raw, nullptr);
  Reader<ilc::TrialControl> reader(b, topic, profile::kControlReader, ReaderMode::Queue);
  ASSERT_TRUE(reader.wait_for_matched(1, kMatchTimeout));

  ilc::TrialControl first;
  first.plant_id(1);
  first.trial(3);
  first.command(ilc::TRIAL_START);
  ilc::TrialControl second = first;
  second.plant_id(2);
  ASSERT_TRUE(raw->write(&first));
  ASSERT_EQ(raw->dispose(&first, eprosima::fastrtps::rtps::c_InstanceHandle_Unknown),
            ReturnCode_t::RETCODE_OK);
  ASSERT_TRUE(raw->write(&second));  // reliable and ordered: arrives after the dispose

  const std::vector<ilc::TrialControl> got = collect(reader, 2, kDataTimeout);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0], first);
  EXPECT_EQ(got[1], second);
  EXPECT_FALSE(reader.wait(200ms));
  EXPECT_EQ(reader.received(), 2u);
  a.publisher().delete_datawriter(raw);
}

TEST(PubSub, SharedNotifierWakesOnAnyReader) {
  DdsParticipant a(loopback_options("supervisor"));
  DdsParticipant b(loopback_options("plant"));
  auto notifier = std::make_shared<Notifier>();
  const std::string sensor_topic = test_topic("sensor");
  const std::string control_topic = test_topic("trial_control");
  Reader<ilc::SensorSample> sensor(b, sensor_topic, profile::kLoopReader, ReaderMode::Latest,
                                   notifier);
  Reader<ilc::TrialControl> control(b, control_topic, profile::kControlReader, ReaderMode::Queue,
                                    notifier);
  Writer<ilc::TrialControl> writer(a, control_topic, profile::kControlWriter);
  ASSERT_TRUE(writer.wait_for_matched(1, kMatchTimeout));

  const std::uint64_t seen = notifier->generation();
  EXPECT_FALSE(notifier->wait_for_change(seen, 50ms));  // nothing written yet
  ilc::TrialControl command;
  command.plant_id(7);
  command.command(ilc::TRIAL_RESET);
  ASSERT_TRUE(writer.write(command));

  EXPECT_TRUE(notifier->wait_for_change(seen, kDataTimeout));
  EXPECT_EQ(control.available(), 1u);
  EXPECT_EQ(sensor.available(), 0u);
  EXPECT_EQ(&sensor.notifier(), &control.notifier());
}

TEST(PubSub, WaitTimesOutWithoutData) {
  DdsParticipant b(loopback_options("controller"));
  Reader<ilc::SensorSample> reader(b, test_topic("sensor"), profile::kLoopReader,
                                   ReaderMode::Latest);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(reader.wait(100ms));
  EXPECT_GE(std::chrono::steady_clock::now() - start, 100ms);
  EXPECT_FALSE(reader.try_pop().has_value());
}

// ---------------------------------------------------------------------------------------------
// The loopback profile: every UDP socket of this process is bound to 127.0.0.1 (no socket on
// 0.0.0.0 as multicast discovery would need, no IPv6). A socket bound to 127.0.0.1 cannot send
// to another host.

// Inodes of this process's sockets, from /proc/self/fd.
std::set<std::string> own_socket_inodes() {
  std::set<std::string> inodes;
  for (int fd = 0; fd < 4096; ++fd) {
    char target[128] = {};
    const std::string link = "/proc/self/fd/" + std::to_string(fd);
    const ssize_t n = readlink(link.c_str(), target, sizeof(target) - 1);
    if (n > 0 && std::strncmp(target, "socket:[", 8) == 0) {
      inodes.insert(std::string(target + 8, static_cast<std::size_t>(n) - 9));
    }
  }
  return inodes;
}

// (local address as in /proc/net/udp, inode) of every socket in `table` owned by us.
std::vector<std::pair<std::string, std::string>> own_sockets(const char* table) {
  const std::set<std::string> inodes = own_socket_inodes();
  std::vector<std::pair<std::string, std::string>> found;
  std::ifstream in(table);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    char local[64] = {};
    char inode[32] = {};
    // sl local rem st tx:rx tr:tm retrnsmt uid timeout inode
    if (std::sscanf(line.c_str(), "%*s %63s %*s %*s %*s %*s %*s %*s %*s %31s", local, inode) == 2 &&
        inodes.count(inode) > 0) {
      found.emplace_back(local, inode);
    }
  }
  return found;
}

TEST(PubSub, LoopbackProfileBindsOnlyTo127001) {
  DdsParticipant a(loopback_options("plant"));
  DdsParticipant b(loopback_options("controller"));
  const std::string topic = test_topic("sensor");
  Writer<ilc::SensorSample> writer(a, topic, profile::kLoopWriter);
  Reader<ilc::SensorSample> reader(b, topic, profile::kLoopReader, ReaderMode::Latest);
  ASSERT_TRUE(reader.wait_for_matched(1, kMatchTimeout));

  const auto udp = own_sockets("/proc/self/net/udp");
  // Two participants: metatraffic and user unicast receivers plus a sender each.
  EXPECT_GE(udp.size(), 4u);
  for (const auto& [local, inode] : udp) {
    EXPECT_EQ(local.substr(0, 9), "0100007F:") << "socket " << inode << " bound to " << local;
  }
  EXPECT_TRUE(own_sockets("/proc/self/net/udp6").empty());
  EXPECT_TRUE(own_sockets("/proc/self/net/tcp").empty());
}

// ---------------------------------------------------------------------------------------------
// A second process: the transport path services use (shared memory / UDP on 127.0.0.1), with
// trial-level samples at their maximum size.

constexpr std::size_t kLargeTrial = ilc::kMaxTrialSamples;

int run_child_trial_writer(const std::string& topic) {
  try {
    DdsParticipant participant(loopback_options("child_plant"));
    Writer<ilc::PlantTrial> writer(participant, topic, profile::kTrialWriter);
    Reader<ilc::PlantTrial> own(participant, topic, profile::kTrialReader, ReaderMode::Queue);
    for (std::uint32_t plant : {0u, 1u}) {
      if (!writer.write(plant_trial(plant, 9, kLargeTrial))) {
        std::fprintf(stderr, "child: write failed\n");
        return 3;
      }
    }
    // Its own reader proves both samples went through the writer's history.
    std::size_t own_samples = 0;
    while (own_samples < 2 && own.wait(5s)) {
      own_samples += own.drain().size();
    }
    std::printf("written %zu vmhwm_kb %ld\n", own_samples, status_kb("VmHWM"));
    std::fflush(stdout);
    // Stay (and keep the samples) until the parent closes our stdin, 20 s at most.
    pollfd in{STDIN_FILENO, POLLIN, 0};
    char byte = 0;
    while (poll(&in, 1, 20000) > 0 && read(STDIN_FILENO, &byte, 1) > 0) {
    }
    return own_samples == 2 ? 0 : 4;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "child: %s\n", e.what());
    return 2;
  }
}

// Counts Fast DDS warnings of a shared-memory port given up for dead ("SHM Listener on port P
// failure", "Existing Port P ... NOT Healthy").
class PortFailureCounter final : public eprosima::fastdds::dds::LogConsumer {
 public:
  explicit PortFailureCounter(std::atomic<int>& count) : count_(count) {}
  void Consume(const eprosima::fastdds::dds::Log::Entry& e) override {
    if (e.message.find("failure") != std::string::npos ||
        e.message.find("NOT Healthy") != std::string::npos)
      ++count_;
  }

 private:
  std::atomic<int>& count_;
};

// `pubsub_test --child-sensor-reader TOPIC [WRITERS [udp]]`: a recorder reader of SensorSample
// (data-sharing off: the shared-memory transport, or UDPv4 only with `udp`) that prints
// "matched" once WRITERS (default 1) writers are, then for every line on stdin "received R
// port_failures F" (samples so far; its shared-memory port given up for dead so far); exits at
// end of stdin (30 s at most).
int run_child_sensor_reader(const std::string& topic, std::size_t writers, bool udp) {
  namespace fdds = eprosima::fastdds::dds;
  static std::atomic<int> failures{0};
  fdds::Log::ClearConsumers();
  fdds::Log::RegisterConsumer(std::make_unique<PortFailureCounter>(failures));
  fdds::Log::SetVerbosity(fdds::Log::Warning);
  try {
    DdsOptions options = loopback_options("child_recorder");
    options.shared_memory = !udp;
    DdsParticipant participant(options);
    Reader<ilc::SensorSample> reader(participant, topic, profile::kRecorderReader,
                                     ReaderMode::Queue);
    if (!reader.wait_for_matched(writers, 20s)) {
      std::fprintf(stderr, "child: no writer matched\n");
      return 3;
    }
    std::printf("matched\n");
    std::fflush(stdout);
    std::size_t received = 0;
    pollfd in{STDIN_FILENO, POLLIN, 0};
    char byte = 0;
    while (poll(&in, 1, 30000) > 0 && read(STDIN_FILENO, &byte, 1) > 0) {
      if (byte != '\n') continue;
      received += reader.drain().size();
      fdds::Log::Flush();
      std::printf("received %zu port_failures %d\n", received, failures.load());
      std::fflush(stdout);
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "child: %s\n", e.what());
    return 2;
  }
}

// `pubsub_test --child-sensor-writer TOPIC`: a loop writer of SensorSample that prints "matched"
// once a reader is, writes samples 100 .. 119 at the first line on stdin, prints "written",
// and exits 0.3 s later (its participant, and with it its shared-memory segment, gone).
int run_child_sensor_writer(const std::string& topic) {
  try {
    DdsParticipant participant(loopback_options("child_plant"));
    Writer<ilc::SensorSample> writer(participant, topic, profile::kLoopWriter);
    if (!writer.wait_for_matched(1, 20s)) return 3;
    std::printf("matched\n");
    std::fflush(stdout);
    pollfd in{STDIN_FILENO, POLLIN, 0};
    char byte = 0;
    if (poll(&in, 1, 30000) <= 0 || read(STDIN_FILENO, &byte, 1) != 1) return 4;
    for (std::uint32_t i = 100; i < 120; ++i) writer.write(sensor_sample(i));
    std::printf("written\n");
    std::fflush(stdout);
    std::this_thread::sleep_for(300ms);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "child: %s\n", e.what());
    return 2;
  }
}

// A child process started from this executable, with pipes to its stdin and stdout.
class ChildProcess {
 public:
  explicit ChildProcess(const std::vector<std::string>& args) {
    int to_child[2];
    int from_child[2];
    if (pipe(to_child) != 0 || pipe(from_child) != 0) {
      throw std::runtime_error("pipe failed");
    }
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, to_child[0], STDIN_FILENO);
    posix_spawn_file_actions_adddup2(&actions, from_child[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&actions, to_child[1]);
    posix_spawn_file_actions_addclose(&actions, from_child[0]);
    std::vector<char*> argv;
    std::string self = "/proc/self/exe";
    argv.push_back(self.data());
    std::vector<std::string> copy = args;
    for (std::string& a : copy) {
      argv.push_back(a.data());
    }
    argv.push_back(nullptr);
    const int rc = posix_spawn(&pid_, self.c_str(), &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    close(to_child[0]);
    close(from_child[1]);
    stdin_ = to_child[1];
    stdout_ = from_child[0];
    if (rc != 0) {
      pid_ = -1;
      throw std::runtime_error(std::string("posix_spawn failed: ") + std::strerror(rc));
    }
  }

  ~ChildProcess() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    close_stdin();
    if (stdout_ >= 0) {
      close(stdout_);
    }
  }

  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  // One line of the child's stdout, or "" when none comes within `timeout`.
  std::string read_line(std::chrono::milliseconds timeout) {
    std::string line;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      pollfd out{stdout_, POLLIN, 0};
      if (poll(&out, 1, static_cast<int>(std::max<long>(left.count(), 1))) <= 0) {
        break;
      }
      char c = 0;
      if (read(stdout_, &c, 1) != 1) {
        break;
      }
      if (c == '\n') {
        return line;
      }
      line.push_back(c);
    }
    return "";
  }

  pid_t pid() const noexcept { return pid_; }

  // Writes one line to the child's stdin; whether it went.
  bool write_line(const std::string& line) {
    const std::string text = line + "\n";
    return stdin_ >= 0 &&
           write(stdin_, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  }

  void close_stdin() {
    if (stdin_ >= 0) {
      close(stdin_);
      stdin_ = -1;
    }
  }

  // Exit code after closing its stdin; -1 if it does not exit within `timeout` (then killed).
  int finish(std::chrono::milliseconds timeout) {
    close_stdin();
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    int status = 0;
    while (std::chrono::steady_clock::now() < deadline) {
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(10ms);
    }
    return -1;
  }

 private:
  pid_t pid_ = -1;
  int stdin_ = -1;
  int stdout_ = -1;
};

TEST(PubSub, LargeTrialsFromAnotherProcessReachALateReader) {
  const std::string topic = test_topic("plant_trial");
  ChildProcess child({"--child-trial-writer", topic});
  const std::string report = child.read_line(20s);
  ASSERT_FALSE(report.empty()) << "the child reported nothing";
  std::size_t written = 0;
  long child_hwm_kb = 0;
  ASSERT_EQ(std::sscanf(report.c_str(), "written %zu vmhwm_kb %ld", &written, &child_hwm_kb), 2)
      << report;
  EXPECT_EQ(written, 2u);
  // One writer and one reader of PlantTrial, two ~2 MiB samples: the memory bounds of
  // trial_writer/trial_reader keep the process small.
  RecordProperty("child_vmhwm_kb", static_cast<int>(child_hwm_kb));
  EXPECT_LT(child_hwm_kb, 100 * 1024) << "child peak RSS " << child_hwm_kb << " kB";

  DdsParticipant learner(loopback_options("learner"));
  Reader<ilc::PlantTrial> reader(learner, topic, profile::kTrialReader, ReaderMode::Queue);
  std::vector<ilc::PlantTrial> got = collect(reader, 2, 10s);
  ASSERT_EQ(got.size(), 2u);
  std::sort(got.begin(), got.end(),
            [](const auto& x, const auto& y) { return x.plant_id() < y.plant_id(); });
  for (std::uint32_t plant : {0u, 1u}) {
    SCOPED_TRACE(plant);
    EXPECT_EQ(got[plant].theta_m().size(), kLargeTrial);
    EXPECT_EQ(got[plant].u().size(), kLargeTrial - 1);
    EXPECT_EQ(got[plant], plant_trial(plant, 9, kLargeTrial));
  }
  EXPECT_EQ(child.finish(10s), 0);
  EXPECT_LT(status_kb("VmHWM"), 200 * 1024) << "this process (all tests so far)";
}

// A reader process stopped for 3 s while it waits for data (SIGSTOP here; a debugger, or a
// machine so loaded that its shared-memory listener thread does not run, in the lab): the
// shared-memory port watchdog of every process that writes to it gives the port up for dead
// when the waiting listener has shown no life between two of its checks (a check when more than
// healthy_check_timeout_ms T passed since the last, the watchdog waking every 1 s; a waiting
// listener shows life every T/3); both sides then rebuild the port, which loses what was in it
// and, with many writers on a loaded machine, was seen to leave the recorder deaf for the rest
// of a run (four rigs). A stop is survived for sure up to about 2T/3: the Fast DDS default
// T = 1 s gives the port up within 3 s, the transport's T = 5 s (deploy/profiles/flexarm.xml,
// flexarm_shm) keeps it: no port failure, and every sample arrives.
TEST(PubSub, AReaderProcessStoppedForThreeSecondsKeepsItsSharedMemoryPort) {
  const std::string topic = test_topic("sensor");
  DdsParticipant plant(loopback_options("plant"));
  Writer<ilc::SensorSample> writer(plant, topic, profile::kLoopWriter);
  ChildProcess child({"--child-sensor-reader", topic});
  ASSERT_EQ(child.read_line(20s), "matched");
  ASSERT_TRUE(writer.wait_for_matched(1, kMatchTimeout));
  // Ten samples from index `first`; then asks the child until it holds `want` (5 s at most).
  // Returns its last answer.
  const auto send_and_count = [&](std::uint32_t first, std::size_t want) {
    for (std::uint32_t i = first; i < first + 10; ++i) writer.write(sensor_sample(i));
    std::string got;
    const std::string prefix = "received " + std::to_string(want) + " ";
    const auto deadline = std::chrono::steady_clock::now() + 5s;
    do {
      std::this_thread::sleep_for(50ms);
      if (!child.write_line("?")) return std::string("child stdin closed");
      got = child.read_line(2s);
    } while (got.rfind(prefix, 0) != 0 && std::chrono::steady_clock::now() < deadline);
    return got;
  };
  EXPECT_EQ(send_and_count(0, 10), "received 10 port_failures 0");
  std::this_thread::sleep_for(500ms);  // the child's listener waits
  ASSERT_EQ(kill(child.pid(), SIGSTOP), 0);
  std::this_thread::sleep_for(3000ms);
  ASSERT_EQ(kill(child.pid(), SIGCONT), 0);
  EXPECT_EQ(send_and_count(10, 20), "received 20 port_failures 0");
  EXPECT_EQ(child.finish(10s), 0);
}

// A reader that is behind (stopped here) while a writer process writes to it and exits: in
// Fast DDS 2.9 its shared-memory listener then meets, at the head of its queue, a message in
// the segment of a process that is gone, cannot open it ("No such file or directory"), and
// stops there for good: nothing more reaches that participant, though it stays matched (seen
// as a recorder deaf for the rest of a run of four rigs, when one rig's processes ended: its
// log then repeats "Error receiving data: No such file or directory" a million times). The same
// reader over UDPv4 only (DdsOptions::shared_memory = false, the services' --udp-only, which
// flexarm-run gives the recorder) has no such queue: it gets every sample written after that.
// (The exited writer's own samples may or may not arrive: the reader may learn first that the
// writer is gone. With shared memory this small case meets the failure only sometimes: it is a
// race in the reader between its listener and the watchdog that unmaps a dead process's
// segment.)
TEST(PubSub, AReaderOverUdpOnlyOutlivesAWriterProcessThatExitedWhileItWasBehind) {
  const std::string topic = test_topic("sensor");
  DdsParticipant plant(loopback_options("plant"));
  Writer<ilc::SensorSample> writer(plant, topic, profile::kLoopWriter);
  ChildProcess reader({"--child-sensor-reader", topic, "2", "udp"});
  ChildProcess leaving({"--child-sensor-writer", topic});
  ASSERT_EQ(leaving.read_line(20s), "matched");
  ASSERT_EQ(reader.read_line(20s), "matched");
  ASSERT_TRUE(writer.wait_for_matched(1, kMatchTimeout));
  ASSERT_EQ(kill(reader.pid(), SIGSTOP), 0);
  ASSERT_TRUE(leaving.write_line("go"));
  EXPECT_EQ(leaving.read_line(10s), "written");
  EXPECT_EQ(leaving.finish(10s), 0);
  std::this_thread::sleep_for(1s);
  ASSERT_EQ(kill(reader.pid(), SIGCONT), 0);
  // Its answer after `sent` more samples of the writer that stayed: at least those.
  std::size_t received = 0;
  for (std::uint32_t round = 0; round < 2; ++round) {
    const std::size_t before = received;
    for (std::uint32_t i = 0; i < 10; ++i) writer.write(sensor_sample(10 * round + i));
    const auto deadline = std::chrono::steady_clock::now() + 5s;
    do {
      std::this_thread::sleep_for(50ms);
      ASSERT_TRUE(reader.write_line("?"));
      const std::string got = reader.read_line(2s);
      ASSERT_EQ(std::sscanf(got.c_str(), "received %zu", &received), 1) << got;
    } while (received < before + 10 && std::chrono::steady_clock::now() < deadline);
    EXPECT_GE(received, before + 10) << "round " << round << ": the reader stopped receiving";
  }
  EXPECT_LE(received, 40u);
  EXPECT_EQ(reader.finish(10s), 0);
}

// ---------------------------------------------------------------------------------------------
// Errors.

template <class F>
std::string thrown_message(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(PubSubErrors, UnknownProfilesAreNamed) {
  DdsParticipant p(loopback_options("errors"));
  const std::string topic = test_topic("sensor");
  EXPECT_THROW(Writer<ilc::SensorSample>(p, topic, "no_such_writer"), std::runtime_error);
  EXPECT_NE(thrown_message([&] {
              Writer<ilc::SensorSample>(p, topic, "no_such_writer");
            }).find("no_such_writer"),
            std::string::npos);
  EXPECT_THROW(Reader<ilc::SensorSample>(p, topic, "no_such_reader", ReaderMode::Queue),
               std::runtime_error);
  EXPECT_NE(thrown_message([&] {
              Reader<ilc::SensorSample>(p, topic, "no_such_reader", ReaderMode::Queue);
            }).find("no_such_reader"),
            std::string::npos);
}

TEST(PubSubErrors, SystemTopicsOnlyTakeTheirType) {
  DdsParticipant p(loopback_options("errors"));
  EXPECT_THROW(Writer<ilc::ActuatorCommand>(p, topic::kSensor, profile::kLoopWriter),
               std::invalid_argument);
  EXPECT_NO_THROW(Writer<ilc::SensorSample>(p, topic::kSensor, profile::kLoopWriter));
  // A private topic keeps the type it was first created with.
  const std::string topic = test_topic("x");
  Writer<ilc::SensorSample> first(p, topic, profile::kLoopWriter);
  EXPECT_THROW(Reader<ilc::TrialState>(p, topic, profile::kControlReader, ReaderMode::Queue),
               std::invalid_argument);
}

TEST(PubSubErrors, MissingProfilesFileIsNamed) {
  DdsOptions options = loopback_options("errors");
  options.profile_file = "/nonexistent/flexarm-profiles.xml";
  EXPECT_THROW(DdsParticipant{options}, std::runtime_error);
  EXPECT_NE(
      thrown_message([&] { DdsParticipant p(options); }).find("/nonexistent/flexarm-profiles.xml"),
      std::string::npos);
}

TEST(PubSubErrors, UnknownParticipantProfileInAGivenFile) {
  DdsOptions options = loopback_options("errors");
  options.participant_profile = "no_such_participant";
  EXPECT_NE(thrown_message([&] { DdsParticipant p(options); }).find("no_such_participant"),
            std::string::npos);
}

TEST(PubSubErrors, EndpointsMayOutliveTheirParticipantHandle) {
  auto participant = std::make_unique<DdsParticipant>(loopback_options("lifetime"));
  const std::string topic = test_topic("sensor");
  auto writer =
      std::make_unique<Writer<ilc::SensorSample>>(*participant, topic, profile::kLoopWriter);
  Reader<ilc::SensorSample> reader(*participant, topic, profile::kLoopReader, ReaderMode::Queue);
  ASSERT_TRUE(reader.wait_for_matched(1, kMatchTimeout));
  participant.reset();  // entities stay alive while endpoints hold them
  EXPECT_TRUE(writer->write(sensor_sample(1)));
  EXPECT_TRUE(reader.wait(kDataTimeout));
  writer.reset();
}

}  // namespace
}  // namespace flexarm::dds

int main(int argc, char** argv) {
  if (argc == 3 && std::string(argv[1]) == "--child-trial-writer") {
    return flexarm::dds::run_child_trial_writer(argv[2]);
  }
  if (argc >= 3 && std::string(argv[1]) == "--child-sensor-reader") {
    return flexarm::dds::run_child_sensor_reader(argv[2], argc >= 4 ? std::stoul(argv[3]) : 1,
                                                 argc >= 5 && std::string(argv[4]) == "udp");
  }
  if (argc == 3 && std::string(argv[1]) == "--child-sensor-writer") {
    return flexarm::dds::run_child_sensor_writer(argv[2]);
  }
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
