// McapRecording (the recorder's run.mcap) read back by the test reader (mcap_test_reader.hpp):
// one omgidl schema per type holding the IDL text, one cdr channel per topic, the samples'
// bytes deserializing to what was written, sequences and times; a chunk per flushChunk(); an
// I/O error (a file size limit standing in for a full disk) kept, not thrown, and the file
// readable up to its last complete chunk.
#include "recorder/mcap_recording.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "cdr_sample.hpp"
#include "dds/topics.hpp"
#include "flexarm_idl/idl_source.hpp"
#include "mcap_test_reader.hpp"

namespace flexarm::recorder {
namespace {

namespace fs = std::filesystem;
using namespace mcap_test;  // the reader (mcap_test_reader.hpp), deserialize (cdr_sample.hpp)

std::string idlFile() {
  const Bytes b = readBytes(std::string(FLEXARM_SOURCE_DIR) + "/idl/flexarm.idl");
  return std::string(b.begin(), b.end());
}

ilc::SensorSample sensor(std::uint32_t t) {
  ilc::SensorSample s;
  s.plant_id(2);
  s.trial(5);
  s.attempt(1);
  s.index(t);
  s.stamp_ns(1'000'000ULL * t + 17);
  s.theta_m(0.25 * t - 1e-9);
  s.arm_acc(-3.5 + t);
  s.theta_a_encoder(1.0 / (t + 3));
  return s;
}

ilc::PlantTrial plantTrial(std::uint32_t samples) {
  ilc::PlantTrial p;
  p.plant_id(2);
  p.trial(5);
  p.attempt(1);
  p.outcome(ilc::TRIAL_ABORTED);
  p.start_ns(100);
  p.end_ns(900);
  p.missed_commands(3);
  p.reason("arm angle limit");
  for (std::uint32_t t = 0; t <= samples; ++t) {
    p.theta_m().push_back(0.001 * t);
    p.arm_acc().push_back(-0.5 * t);
    p.theta_a_encoder().push_back(0.002 * t);
    if (t < samples) p.u().push_back(0.1 * t);
  }
  return p;
}

class McapRecordingTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) /
           ("mcap_recording_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST(IdlSource, IsTheIdlFileByteForByte) {
  const std::string idl = idlFile();
  ASSERT_GT(idl.size(), 1000U);
  EXPECT_EQ(ilc::idlSource(), idl);
}

TEST(IdlTypes, SerializedBytesRoundTripAndStartWithTheLittleEndianCdrHeader) {
  const ilc::SensorSample s = sensor(7);
  ilc::SensorSamplePubSubType type;
  ilc::SensorSample copy = s;
  const std::uint32_t size = type.getSerializedSizeProvider(&copy)();
  eprosima::fastrtps::rtps::SerializedPayload_t payload(size);
  ASSERT_TRUE(type.serialize(&copy, &payload));
  // 4 x uint32, uint64, 3 x double = 48 bytes after the 4-byte encapsulation (CDR_LE: 0, 1).
  ASSERT_EQ(payload.length, 52U);
  EXPECT_EQ(payload.data[0], 0x00);
  EXPECT_EQ(payload.data[1], 0x01);
  const Bytes bytes(payload.data, payload.data + payload.length);
  EXPECT_EQ(deserialize<ilc::SensorSample>(bytes), s);
}

TEST_F(McapRecordingTest, OneSchemaPerTypeOneChannelPerTopicAndTheSamplesReadBack) {
  const std::string path = file("run.mcap");
  std::vector<ilc::SensorSample> sensors;
  const ilc::PlantTrial record = plantTrial(375);
  ilc::TrialControl stop;
  stop.plant_id(2);
  stop.trial(5);
  stop.attempt(1);
  stop.command(ilc::TRIAL_STOP);
  stop.samples(375);
  ilc::ServiceStatus status;
  status.role(ilc::ROLE_PLANT);
  status.plant_id(2);
  status.last_error("sensor.index: 9 after 7");
  {
    McapOptions o;
    o.sync_chunks = false;
    McapRecording rec(path, o);
    for (std::uint32_t t = 0; t < 3; ++t) {
      sensors.push_back(sensor(t));
      rec.write(dds::topic::kSensor, sensors.back(), 5'000 + 10 * t, 4'000 + 10 * t);
    }
    rec.write(dds::topic::kTrialControl, stop, 6'000, 5'900);
    rec.flushChunk();
    EXPECT_EQ(rec.chunkCount(), 1U);
    rec.write(dds::topic::kPlantTrial, record, 7'000, 0);  // no source timestamp
    rec.write(dds::topic::kStatus, status, 8'000, 7'999);
    EXPECT_EQ(rec.messageCount(), 6U);
    EXPECT_FALSE(rec.failed()) << rec.error();
  }  // the destructor closes
  const ReadFile f = readMcap(readBytes(path), Mode::kComplete);
  const std::string idl = idlFile();

  // Every topic's channel, named as on the wire, with its type's omgidl schema.
  const auto& topics = dds::all_topics();
  ASSERT_EQ(f.channels.size(), topics.size());
  ASSERT_EQ(f.schemas.size(), topics.size());  // one type per topic
  std::map<std::string, std::uint16_t> channel_of;
  for (const auto& [id, ch] : f.channels) {
    channel_of[ch.topic] = id;
    EXPECT_EQ(ch.encoding, "cdr") << ch.topic;
    const dds::TopicSpec& spec = dds::topic_spec(ch.topic);
    const ReadSchema& schema = f.schemas.at(ch.schema_id);
    EXPECT_EQ(schema.name, spec.type_name) << ch.topic;
    EXPECT_EQ(schema.encoding, "omgidl");
    EXPECT_EQ(schema.data, idl);
  }
  EXPECT_EQ(f.schemas.at(f.channels.at(channel_of.at("flexarm/sensor")).schema_id).name,
            "ilc::SensorSample");

  ASSERT_EQ(f.messages.size(), 6U);
  ASSERT_EQ(f.chunks.size(), 2U);  // the flushed one and the one close() wrote
  EXPECT_EQ(f.chunks[0].messages, 4U);
  EXPECT_EQ(f.chunks[0].compression, "zstd");
  for (std::uint32_t t = 0; t < 3; ++t) {
    const ReadMessage& m = f.messages[t];
    EXPECT_EQ(m.channel, channel_of.at("flexarm/sensor"));
    EXPECT_EQ(m.sequence, t + 1);  // per channel, from 1
    EXPECT_EQ(m.log_time, 5'000 + 10 * t);
    EXPECT_EQ(m.publish_time, 4'000 + 10 * t);
    EXPECT_EQ(m.data.size(), 52U);
    EXPECT_EQ(deserialize<ilc::SensorSample>(m.data), sensors[t]) << t;
  }
  EXPECT_EQ(f.messages[3].channel, channel_of.at("flexarm/trial_control"));
  EXPECT_EQ(f.messages[3].sequence, 1U);
  EXPECT_EQ(deserialize<ilc::TrialControl>(f.messages[3].data), stop);
  const ReadMessage& p = f.messages[4];
  EXPECT_EQ(p.channel, channel_of.at("flexarm/plant_trial"));
  EXPECT_EQ(p.log_time, 7'000U);
  EXPECT_EQ(p.publish_time, 7'000U) << "no source timestamp: the log time";
  const ilc::PlantTrial got = deserialize<ilc::PlantTrial>(p.data);
  EXPECT_EQ(got, record);
  EXPECT_EQ(got.reason(), "arm angle limit");
  EXPECT_EQ(got.u().size(), 375U);
  EXPECT_EQ(deserialize<ilc::ServiceStatus>(f.messages[5].data), status);
  EXPECT_EQ(f.statistics->channel_counts.at(channel_of.at("flexarm/sensor")), 3U);
}

TEST_F(McapRecordingTest, AnotherTypeOrAnUnknownTopicIsRefusedNamingIt) {
  McapRecording rec(file("run.mcap"));
  using testing::HasSubstr;
  try {
    rec.write(dds::topic::kCommand, sensor(0), 1, 1);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("flexarm/command"));
    EXPECT_THAT(e.what(), HasSubstr("ilc::SensorSample"));
  }
  EXPECT_THROW(rec.write("flexarm/nothing", sensor(0), 1, 1), std::invalid_argument);
  EXPECT_FALSE(rec.failed());
  EXPECT_EQ(rec.messageCount(), 0U);
}

TEST_F(McapRecordingTest, AnExistingFileIsRefusedAndTheNextNameIsFree) {
  { McapRecording rec(file("run.mcap")); }
  EXPECT_THROW(McapRecording rec(file("run.mcap")), std::runtime_error);
  EXPECT_EQ(mcapPathBeside(file("run.db")), file("run.1.mcap"));
  EXPECT_EQ(mcapPathBeside(file("plant3.db")), file("plant3.mcap"));
}

// A file size limit (RLIMIT_FSIZE, SIGXFSZ ignored: write() fails with EFBIG) stands in for a
// full disk. In a child process: the recording keeps the error and throws nothing; the file
// holds the chunks written before it, readable as a killed recorder's.
TEST_F(McapRecordingTest, AFullDiskIsKeptNotThrownAndTheFileReadsUpToItsLastChunk) {
  const std::string path = file("run.mcap");
  const rlim_t limit = 400 * 1024;  // the 11 schemas take about 110 kB
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::signal(SIGXFSZ, SIG_IGN);
    const rlimit rl{limit, limit};
    ::setrlimit(RLIMIT_FSIZE, &rl);
    int code = 1;
    try {
      McapOptions o;
      o.compression = McapCompression::kNone;
      o.chunk_size = 32 * 1024;
      o.sync_chunks = false;
      McapRecording rec(path, o);
      const ilc::PlantTrial p = plantTrial(375);  // about 12 kB
      int i = 0;
      for (; i < 200 && !rec.failed(); ++i) rec.write(dds::topic::kPlantTrial, p, 1000 + i, 999);
      rec.flushChunk();  // nothing more after a failure
      rec.close();
      if (rec.failed() && rec.error().find("File too large") != std::string::npos && i < 200 &&
          rec.chunkCount() >= 3)
        code = 0;
    } catch (...) {
      code = 3;
    }
    std::_Exit(code);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0);
  const Bytes bytes = readBytes(path);
  EXPECT_LE(bytes.size(), limit);
  EXPECT_THROW(readMcap(bytes, Mode::kComplete), std::runtime_error);
  const ReadFile f = readMcap(bytes, Mode::kNoSummary);
  EXPECT_GE(f.chunks.size(), 3U);
  ASSERT_GT(f.messages.size(), 0U);
  const ilc::PlantTrial p = plantTrial(375);
  for (std::size_t i = 0; i < f.messages.size(); ++i) {
    EXPECT_EQ(f.messages[i].sequence, i + 1);
    EXPECT_EQ(deserialize<ilc::PlantTrial>(f.messages[i].data), p) << i;
  }
}

}  // namespace
}  // namespace flexarm::recorder
