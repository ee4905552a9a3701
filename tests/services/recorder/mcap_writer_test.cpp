// McapWriter read back by an independent reader written from the MCAP specification
// (mcap_test_reader.hpp): every record, the indexes and the summary, CRCs, compressions,
// truncation at every byte, a writer killed with SIGKILL, errors, and the size of a run.
#include "recorder/mcap_writer.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "mcap_test_reader.hpp"

namespace flexarm::recorder {
namespace {

namespace fs = std::filesystem;
using namespace mcap_test;  // the reader (mcap_test_reader.hpp)

// ---------------------------------------------------------------------------------------
// Helpers.

std::string readText(const std::string& path) {
  const Bytes b = readBytes(path);
  return std::string(b.begin(), b.end());
}

class McapWriterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "_" + info->name();
    std::replace(name.begin(), name.end(), '/', '_');
    dir_ = fs::path(::testing::TempDir()) / ("mcap_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

struct Sent {
  std::uint16_t channel;
  std::uint32_t sequence;
  std::uint64_t log_time, publish_time;
  Bytes data;
};

// `count` messages over `channels` channels (ids 1 ..), sizes 0 .. 90 bytes, log times
// mostly increasing with every 7th one a little earlier than its predecessor.
std::vector<Sent> makeMessages(std::size_t count, std::uint16_t channels) {
  std::vector<Sent> out;
  for (std::size_t i = 0; i < count; ++i) {
    Sent s;
    s.channel = static_cast<std::uint16_t>(1 + i % channels);
    s.sequence = static_cast<std::uint32_t>(i / channels);
    s.log_time = 1'000'000'000ULL + 1000 * i - (i % 7 == 0 ? 1500 : 0);
    s.publish_time = s.log_time - 200 - i % 5;
    s.data.resize((i * 37) % 91);
    for (std::size_t k = 0; k < s.data.size(); ++k) {
      s.data[k] = static_cast<std::uint8_t>((i * 131 + k * 7) & 0xFF);
    }
    out.push_back(std::move(s));
  }
  return out;
}

template <typename E, typename F>
std::string messageOf(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "(no exception)";
}

void expectSame(const std::vector<Sent>& sent, const std::vector<ReadMessage>& got,
                std::size_t count) {
  ASSERT_EQ(got.size(), count);
  for (std::size_t i = 0; i < count; ++i) {
    EXPECT_EQ(got[i].channel, sent[i].channel) << i;
    EXPECT_EQ(got[i].sequence, sent[i].sequence) << i;
    EXPECT_EQ(got[i].log_time, sent[i].log_time) << i;
    EXPECT_EQ(got[i].publish_time, sent[i].publish_time) << i;
    EXPECT_EQ(got[i].data, sent[i].data) << i;
  }
}

// A writer with the flexarm.idl schema on two topics and one channel without schema.
void addChannels(McapWriter& w, const std::string& idl) {
  const std::uint16_t sample = w.addSchema("ilc::SensorSample", "omgidl", idl);
  const std::uint16_t command = w.addSchema("ilc::ActuatorCommand", "omgidl", idl);
  ASSERT_EQ(w.addChannel(sample, "flexarm/sensor", "cdr",
                         {{"plant", "1"}, {"qos", "reliable, keep_last 64"}}),
            1);
  ASSERT_EQ(w.addChannel(command, "flexarm/command", "cdr"), 2);
  ASSERT_EQ(w.addChannel(0, "flexarm/raw", "cdr"), 3);
}

void writeAll(McapWriter& w, const std::vector<Sent>& ms) {
  for (const Sent& s : ms) {
    w.write(s.channel, s.sequence, s.log_time, s.publish_time, s.data.data(), s.data.size());
  }
}

// ---------------------------------------------------------------------------------------
// Round trip, per compression.

class McapRoundTrip : public McapWriterTest,
                      public ::testing::WithParamInterface<McapCompression> {};

TEST_P(McapRoundTrip, EveryMessageReadsBackAcrossManyChunks) {
  const std::string idl = readText(std::string(FLEXARM_SOURCE_DIR) + "/idl/flexarm.idl");
  ASSERT_GT(idl.size(), 1000U);
  const auto sent = makeMessages(3000, 3);
  const std::string path = file("run.mcap");
  {
    McapOptions o;
    o.compression = GetParam();
    o.chunk_size = 4096;
    o.profile = "";
    o.library = "flexarm-recorder test";
    o.sync_chunks = false;
    McapWriter w(path, o);
    addChannels(w, idl);
    writeAll(w, sent);
    EXPECT_EQ(w.messageCount(), 3000U);
    w.close();
    EXPECT_TRUE(w.closed());
    EXPECT_EQ(w.bytesWritten(), fs::file_size(path));
    EXPECT_GE(w.chunkCount(), 30U);  // about 3000 * 70 bytes / 4096
  }
  const ReadFile f = readMcap(readBytes(path), Mode::kComplete);
  EXPECT_EQ(f.profile, "");
  EXPECT_EQ(f.library, "flexarm-recorder test");
  ASSERT_EQ(f.schemas.size(), 2U);
  EXPECT_EQ(f.schemas.at(1).name, "ilc::SensorSample");
  EXPECT_EQ(f.schemas.at(1).encoding, "omgidl");
  EXPECT_EQ(f.schemas.at(1).data, idl);
  EXPECT_EQ(f.schemas.at(2).name, "ilc::ActuatorCommand");
  ASSERT_EQ(f.channels.size(), 3U);
  EXPECT_EQ(f.channels.at(1).topic, "flexarm/sensor");
  EXPECT_EQ(f.channels.at(1).encoding, "cdr");
  EXPECT_EQ(f.channels.at(1).metadata.at("qos"), "reliable, keep_last 64");
  EXPECT_EQ(f.channels.at(3).schema_id, 0);
  expectSame(sent, f.messages, sent.size());
  EXPECT_GE(f.chunks.size(), 30U);
  for (std::size_t i = 0; i < f.chunks.size(); ++i) {
    EXPECT_EQ(f.chunks[i].compression, mcapCompressionName(GetParam()));
    // All but the last reach chunk_size.
    if (i + 1 < f.chunks.size()) {
      EXPECT_GE(f.chunks[i].uncompressed_size, 4096U) << i;
    }
  }
  EXPECT_EQ(f.statistics->message_count, 3000U);
  EXPECT_EQ(f.statistics->channel_counts.at(2), 1000U);
  // Summary Offsets for Schema, Channel, Statistics and Chunk Index.
  EXPECT_EQ(f.summary_offsets.size(), 4U);
}

TEST_P(McapRoundTrip, TruncatedAtEveryByteReadsUpToTheLastCompleteChunk) {
  const auto sent = makeMessages(160, 2);
  const std::string path = file("run.mcap");
  {
    McapOptions o;
    o.compression = GetParam();
    o.chunk_size = 1000;
    o.sync_chunks = false;
    McapWriter w(path, o);
    w.addSchema("ilc::SensorSample", "omgidl", "struct SensorSample { long trial; };");
    w.addChannel(1, "a", "cdr");
    w.addChannel(1, "b", "cdr");
    writeAll(w, sent);
  }  // the destructor closes
  const Bytes whole = readBytes(path);
  const ReadFile full = readMcap(whole, Mode::kComplete);
  ASSERT_GE(full.chunks.size(), 5U);
  // A prefix of length L holds the messages of the chunks that end at or before L.
  for (std::size_t len = 8; len <= whole.size(); ++len) {
    const Bytes prefix(whole.begin(), whole.begin() + static_cast<std::ptrdiff_t>(len));
    std::size_t expected = 0;
    for (const ReadChunk& c : full.chunks) {
      if (c.offset + c.length <= len) expected += c.messages;
    }
    ReadFile f;
    try {
      f = readMcap(prefix, Mode::kNoSummary);
    } catch (const std::exception& e) {
      FAIL() << "prefix of " << len << " bytes: " << e.what();
    }
    ASSERT_EQ(f.messages.size(), expected) << "prefix of " << len << " bytes";
    for (std::size_t i = 0; i < expected; ++i) {
      const Sent& a = sent[i];
      const ReadMessage& b = f.messages[i];
      ASSERT_TRUE(a.channel == b.channel && a.sequence == b.sequence && a.log_time == b.log_time &&
                  a.publish_time == b.publish_time && a.data == b.data)
          << "prefix of " << len << " bytes, message " << i;
    }
    // Not a complete file: checked at every 16th length and over the last 64 bytes.
    if (len < whole.size() && (len % 16 == 0 || len + 64 > whole.size())) {
      EXPECT_THROW(readMcap(prefix, Mode::kComplete), std::runtime_error) << len;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Compressions, McapRoundTrip,
                         ::testing::Values(McapCompression::kNone, McapCompression::kZstd,
                                           McapCompression::kLz4),
                         [](const auto& info) {
                           return std::string(info.param == McapCompression::kNone
                                                  ? "none"
                                                  : mcapCompressionName(info.param));
                         });

// ---------------------------------------------------------------------------------------
// Structure.

TEST_F(McapWriterTest, AnEmptyFileHasHeaderDataEndSummaryAndFooter) {
  const std::string path = file("empty.mcap");
  McapOptions o;
  o.profile = "flexarm";
  { McapWriter w(path, o); }
  const ReadFile f = readMcap(readBytes(path), Mode::kComplete);
  EXPECT_EQ(f.profile, "flexarm");
  EXPECT_EQ(f.library, "flexarm-recorder");
  EXPECT_TRUE(f.messages.empty());
  EXPECT_TRUE(f.chunks.empty());
  EXPECT_EQ(f.statistics->message_count, 0U);
  EXPECT_EQ(f.statistics->start_time, 0U);
  EXPECT_EQ(f.statistics->chunk_count, 0U);
  EXPECT_EQ(f.summary_offsets.size(), 1U);  // Statistics only
}

TEST_F(McapWriterTest, ChannelsAddedMidStreamPrecedeTheirFirstMessage) {
  const std::string path = file("run.mcap");
  McapOptions o;
  o.chunk_size = 1 << 20;
  o.sync_chunks = false;
  McapWriter w(path, o);
  const std::uint8_t byte = 7;
  w.addChannel(0, "first", "cdr");
  w.write(1, 0, 10, 9, &byte, 1);
  // Written to the data section now, before the chunk that holds the message on "first".
  EXPECT_EQ(w.addSchema("ilc::TrialState", "omgidl", "struct TrialState { long trial; };"), 1);
  EXPECT_EQ(w.addChannel(1, "second", "cdr"), 2);
  w.write(2, 0, 20, 19, nullptr, 0);
  w.flushChunk();
  w.flushChunk();  // nothing open: no empty chunk
  w.write(1, 1, 30, 29, &byte, 1);
  w.close();
  w.close();  // a second close does nothing
  const ReadFile f = readMcap(readBytes(path), Mode::kComplete);
  ASSERT_EQ(f.chunks.size(), 2U);
  EXPECT_EQ(f.chunks[0].messages, 2U);
  EXPECT_EQ(f.chunks[0].start_time, 10U);
  EXPECT_EQ(f.chunks[0].end_time, 20U);
  ASSERT_EQ(f.messages.size(), 3U);
  EXPECT_TRUE(f.messages[1].data.empty());
  EXPECT_EQ(f.statistics->start_time, 10U);
  EXPECT_EQ(f.statistics->end_time, 30U);
}

TEST_F(McapWriterTest, TheReaderRefusesACorruptedChunkOrIndex) {
  const auto sent = makeMessages(100, 1);
  const std::string path = file("run.mcap");
  {
    McapOptions o;
    o.compression = McapCompression::kNone;
    o.chunk_size = 1000;
    o.sync_chunks = false;
    McapWriter w(path, o);
    w.addChannel(0, "a", "cdr");
    writeAll(w, sent);
  }
  const Bytes good = readBytes(path);
  const ReadFile f = readMcap(good, Mode::kComplete);
  ASSERT_GE(f.chunks.size(), 2U);
  auto refused = [](const Bytes& b) {
    return messageOf<std::runtime_error>([&] { readMcap(b, Mode::kComplete); });
  };
  // A byte of a message inside the second chunk (after its 9 + 8 + 8 + 8 + 4 + 4 + 8 bytes).
  Bytes bad = good;
  bad[f.chunks[1].offset + 49 + 40] ^= 0x01;
  EXPECT_THAT(refused(bad), testing::HasSubstr("chunk crc"));
  // A byte of the summary (the first summary record's length): summary_crc or framing fails.
  bad = good;
  const std::size_t summary_field = good.size() - 8 - 4 - 16;  // Footer's summary_start
  std::uint64_t start = 0;
  for (int i = 0; i < 8; ++i) start |= std::uint64_t{good[summary_field + i]} << (8 * i);
  bad[start + 1] ^= 0x01;
  EXPECT_NE(refused(bad), "(no exception)");
}

// ---------------------------------------------------------------------------------------
// Crash: a writer killed with SIGKILL, then a restarted one in a new file.

// abandon() leaves the file as a killed writer would: its complete chunks, no summary.
TEST_F(McapWriterTest, AnAbandonedFileKeepsItsCompleteChunksAndNothingMore) {
  const auto sent = makeMessages(40, 2);
  const std::string path = file("run.mcap");
  McapOptions o;
  o.sync_chunks = false;
  McapWriter w(path, o);
  w.addSchema("ilc::SensorSample", "omgidl", "struct SensorSample { long trial; };");
  w.addChannel(1, "a", "cdr");
  w.addChannel(1, "b", "cdr");
  const std::vector<Sent> first(sent.begin(), sent.begin() + 25);
  writeAll(w, first);
  w.flushChunk();
  writeAll(w, std::vector<Sent>(sent.begin() + 25, sent.end()));  // in the open chunk
  const std::uint64_t written = w.bytesWritten();
  w.abandon();
  EXPECT_TRUE(w.closed());
  w.abandon();  // a second call does nothing
  w.close();    // nor does close()
  EXPECT_THROW(w.write(1, 0, 0, 0, nullptr, 0), std::logic_error);
  const Bytes bytes = readBytes(path);
  EXPECT_EQ(bytes.size(), written);
  EXPECT_THROW(readMcap(bytes, Mode::kComplete), std::runtime_error);
  const ReadFile f = readMcap(bytes, Mode::kNoSummary);
  EXPECT_EQ(f.chunks.size(), 1U);
  expectSame(first, f.messages, first.size());
}

TEST_F(McapWriterTest, AWriterKilledWithSigkillLeavesItsCompleteChunksReadable) {
  const auto sent = makeMessages(700, 2);
  const std::string path = nextMcapPath(dir_.string());
  ASSERT_EQ(path, file("run.mcap"));
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    try {
      McapOptions o;
      o.compression = McapCompression::kZstd;
      o.chunk_size = 1 << 20;  // no chunk fills up: only flushChunk() writes one
      McapWriter w(path, o);
      w.addChannel(0, "a", "cdr");
      w.addChannel(0, "b", "cdr");
      for (std::size_t i = 0; i < 700; ++i) {
        const Sent& s = sent[i];
        w.write(s.channel, s.sequence, s.log_time, s.publish_time, s.data.data(), s.data.size());
        if (i == 299 || i == 499) w.flushChunk();
      }
      ::kill(::getpid(), SIGKILL);  // 200 messages in the open chunk
    } catch (...) {
    }
    ::_exit(3);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status)) << "child exit status " << status;
  EXPECT_EQ(WTERMSIG(status), SIGKILL);

  const Bytes left = readBytes(path);
  EXPECT_THROW(readMcap(left, Mode::kComplete), std::runtime_error);  // no summary, no footer
  const ReadFile f = readMcap(left, Mode::kNoSummary);
  EXPECT_EQ(f.chunks.size(), 2U);
  EXPECT_FALSE(f.data_end);
  expectSame(sent, f.messages, 500);

  // The restarted recorder writes run.1.mcap; run.mcap is left as it was.
  const std::string next = nextMcapPath(dir_.string());
  EXPECT_EQ(next, file("run.1.mcap"));
  EXPECT_THROW(McapWriter(path, McapOptions{}), std::runtime_error);
  {
    McapWriter w(next);
    w.addChannel(0, "a", "cdr");
    w.write(1, 0, 1, 1, nullptr, 0);
  }
  EXPECT_EQ(readMcap(readBytes(next), Mode::kComplete).messages.size(), 1U);
  EXPECT_EQ(readBytes(path), left);
  EXPECT_EQ(nextMcapPath(dir_.string()), file("run.2.mcap"));
}

// ---------------------------------------------------------------------------------------
// Bad input.

TEST_F(McapWriterTest, BadArgumentsThrowNamingTheValue) {
  using testing::HasSubstr;
  McapOptions zero;
  zero.chunk_size = 0;
  EXPECT_THAT(messageOf<std::invalid_argument>([&] { McapWriter(file("z.mcap"), zero); }),
              HasSubstr("chunk_size 0"));
  EXPECT_FALSE(fs::exists(file("z.mcap")));
  EXPECT_THAT(messageOf<std::invalid_argument>([] { parseMcapCompression("gzip"); }),
              HasSubstr("'gzip'"));
  EXPECT_EQ(parseMcapCompression("lz4"), McapCompression::kLz4);
  EXPECT_EQ(parseMcapCompression("none"), McapCompression::kNone);

  McapWriter w(file("run.mcap"));
  EXPECT_THAT(messageOf<std::invalid_argument>([&] { w.addChannel(3, "t", "cdr"); }),
              HasSubstr("unknown schema id 3"));
  EXPECT_THAT(messageOf<std::invalid_argument>([&] { w.addChannel(0, "", "cdr"); }),
              HasSubstr("empty topic"));
  EXPECT_THAT(messageOf<std::invalid_argument>([&] { w.addChannel(0, "t", ""); }),
              HasSubstr("'t' with an empty message_encoding"));
  EXPECT_THAT(messageOf<std::invalid_argument>([&] { w.addSchema("", "omgidl", "x"); }),
              HasSubstr("empty name"));
  EXPECT_THAT(messageOf<std::invalid_argument>([&] { w.addSchema("S", "", "xyz"); }),
              HasSubstr("'S' without encoding has 3 bytes"));
  EXPECT_THAT(messageOf<std::invalid_argument>([&] { w.write(7, 0, 0, 0, nullptr, 0); }),
              HasSubstr("unknown channel id 7"));
  EXPECT_THAT(messageOf<std::invalid_argument>([&] { w.write(0, 0, 0, 0, nullptr, 0); }),
              HasSubstr("unknown channel id 0"));
  w.addChannel(0, "t", "cdr");
  EXPECT_THAT(messageOf<std::invalid_argument>([&] { w.write(1, 0, 0, 0, nullptr, 5); }),
              HasSubstr("5 bytes from a null pointer"));
  w.close();
  EXPECT_THAT(messageOf<std::logic_error>([&] { w.write(1, 0, 0, 0, nullptr, 0); }),
              HasSubstr("after close()"));
  // Nothing refused reached the file.
  const ReadFile f = readMcap(readBytes(file("run.mcap")), Mode::kComplete);
  EXPECT_EQ(f.channels.size(), 1U);
  EXPECT_TRUE(f.schemas.empty());
  EXPECT_TRUE(f.messages.empty());
}

TEST_F(McapWriterTest, IoErrorsNameThePathAndErrno) {
  using testing::HasSubstr;
  const std::string missing = file("no/such/dir/run.mcap");
  const std::string m = messageOf<std::runtime_error>([&] { McapWriter w(missing); });
  EXPECT_THAT(m, HasSubstr(missing));
  EXPECT_THAT(m, HasSubstr("No such file or directory"));
  { McapWriter w(file("run.mcap")); }
  const std::string e = messageOf<std::runtime_error>([&] { McapWriter w(file("run.mcap")); });
  EXPECT_THAT(e, HasSubstr(file("run.mcap")));
  EXPECT_THAT(e, HasSubstr("File exists"));
  // A file as the directory: the name cannot be checked.
  EXPECT_THAT(messageOf<std::runtime_error>([&] { nextMcapPath(file("run.mcap")); }),
              HasSubstr("Not a directory"));
}

TEST_F(McapWriterTest, NextMcapPathIsTheFirstFreeName) {
  const std::string d = dir_.string();
  EXPECT_EQ(nextMcapPath(d), file("run.mcap"));
  EXPECT_EQ(nextMcapPath(d + "/", "trial"), file("trial.mcap"));
  std::ofstream(file("run.mcap")).put('x');
  EXPECT_EQ(nextMcapPath(d), file("run.1.mcap"));
  std::ofstream(file("run.1.mcap")).put('x');
  std::ofstream(file("run.3.mcap")).put('x');
  EXPECT_EQ(nextMcapPath(d), file("run.2.mcap"));
  EXPECT_THAT(messageOf<std::invalid_argument>([&] { nextMcapPath(d, "a/b"); }),
              testing::HasSubstr("'a/b'"));
  EXPECT_THROW(nextMcapPath(d, ""), std::invalid_argument);
  EXPECT_THROW(nextMcapPath(""), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------
// Size on a synthetic run: 41 trials x 376 SensorSamples, each the 4-byte CDR encapsulation
// header and the 48-byte @final struct (4 x uint32, uint64 stamp, 3 doubles), 1 MiB chunks.

Bytes sensorSample(std::uint32_t trial, std::uint32_t t) {
  Bytes b = {0x00, 0x01, 0x00, 0x00};  // CDR_LE
  auto put = [&b](const void* p, std::size_t n) {
    const auto* q = static_cast<const std::uint8_t*>(p);
    b.insert(b.end(), q, q + n);
  };
  const std::uint32_t plant = 1, attempt = 1;
  const std::uint64_t stamp = 5'000'000'000ULL + trial * 10'000'000'000ULL + t * 2'000'000ULL;
  const double ts = 0.002 * t;
  const double theta_m = 0.5 * std::sin(6.0 * ts) * (1.0 - std::exp(-0.1 * trial));
  const double arm_acc = -18.0 * std::sin(6.0 * ts) + 1e-3 * std::cos(977.0 * t + trial);
  const double theta_a = theta_m - 0.01 * std::sin(31.0 * ts);
  put(&plant, 4);
  put(&trial, 4);
  put(&attempt, 4);
  put(&t, 4);
  put(&stamp, 8);
  put(&theta_m, 8);
  put(&arm_acc, 8);
  put(&theta_a, 8);
  return b;
}

TEST_F(McapWriterTest, SizeOfASyntheticRun) {
  const std::string idl = readText(std::string(FLEXARM_SOURCE_DIR) + "/idl/flexarm.idl");
  std::map<McapCompression, std::uint64_t> size;
  std::uint64_t payload = 0;
  for (McapCompression c :
       {McapCompression::kNone, McapCompression::kZstd, McapCompression::kLz4}) {
    const std::string path =
        file(std::string("run_") + (c == McapCompression::kNone ? "none" : mcapCompressionName(c)) +
             ".mcap");
    McapOptions o;
    o.compression = c;
    McapWriter w(path, o);
    const std::uint16_t ch =
        w.addChannel(w.addSchema("ilc::SensorSample", "omgidl", idl), "flexarm/sensor", "cdr");
    payload = 0;
    std::uint32_t seq = 0;
    for (std::uint32_t trial = 0; trial < 41; ++trial) {
      for (std::uint32_t t = 0; t < 376; ++t) {
        const Bytes m = sensorSample(trial, t);
        ASSERT_EQ(m.size(), 52U);
        const std::uint64_t stamp = 5'000'000'000ULL + trial * 10'000'000'000ULL + t * 2'000'000ULL;
        w.write(ch, ++seq, stamp + 150'000, stamp, m.data(), m.size());
        payload += m.size();
      }
    }
    w.close();
    size[c] = fs::file_size(path);
    const ReadFile f = readMcap(readBytes(path), Mode::kComplete);
    EXPECT_EQ(f.messages.size(), 41U * 376U);
    std::cout << "[ size     ] " << (c == McapCompression::kNone ? "none" : mcapCompressionName(c))
              << ": " << size[c] << " bytes in " << f.chunks.size() << " chunks, payload "
              << payload << " bytes, idl " << idl.size() << " bytes\n";
  }
  EXPECT_LT(size[McapCompression::kZstd], size[McapCompression::kNone]);
  EXPECT_LT(size[McapCompression::kLz4], size[McapCompression::kNone]);
}

}  // namespace
}  // namespace flexarm::recorder
