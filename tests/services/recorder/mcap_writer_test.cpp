// McapWriter read back by an independent reader written here from the MCAP specification
// (https://mcap.dev/spec): every record's opcode and length, the Header, Schema, Channel and
// Message records (inside decompressed chunks), the Message Index records after each chunk,
// Data End, the summary (Schema, Channel, Statistics, Chunk Index, each group once), the
// Summary Offset records and the Footer. CRCs are checked with zlib's crc32, chunks are
// decompressed with libzstd and liblz4's frame API.
#include "recorder/mcap_writer.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <lz4frame.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>
#include <zstd.h>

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

namespace flexarm::recorder {
namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;

// ---------------------------------------------------------------------------------------
// The reader.

std::uint32_t zcrc(const std::uint8_t* p, std::size_t n) {
  return static_cast<std::uint32_t>(::crc32(::crc32(0L, Z_NULL, 0), p, static_cast<uInt>(n)));
}

// Thrown when the bytes end inside a field: the reader without summary stops there.
struct Truncated : std::runtime_error {
  using std::runtime_error::runtime_error;
};

void require(bool ok, const std::string& what) {
  if (!ok) throw std::runtime_error("malformed mcap: " + what);
}

// Little-endian fields from [p, p + n).
class Cursor {
 public:
  Cursor(const std::uint8_t* p, std::size_t n) : p_(p), n_(n) {}
  std::size_t pos() const { return pos_; }
  std::size_t left() const { return n_ - pos_; }
  const std::uint8_t* here() const { return p_ + pos_; }
  std::uint64_t uint(int bytes) {
    need(static_cast<std::size_t>(bytes));
    std::uint64_t v = 0;
    for (int i = 0; i < bytes; ++i) v |= static_cast<std::uint64_t>(p_[pos_ + i]) << (8 * i);
    pos_ += static_cast<std::size_t>(bytes);
    return v;
  }
  std::uint8_t u8() { return static_cast<std::uint8_t>(uint(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(uint(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(uint(4)); }
  std::uint64_t u64() { return uint(8); }
  Bytes bytes(std::size_t n) {
    need(n);
    Bytes b(p_ + pos_, p_ + pos_ + n);
    pos_ += n;
    return b;
  }
  std::string str() {
    const Bytes b = bytes(u32());
    return std::string(b.begin(), b.end());
  }
  std::map<std::string, std::string> stringMap() {
    const std::uint32_t len = u32();
    need(len);
    Cursor m(p_ + pos_, len);
    pos_ += len;
    std::map<std::string, std::string> out;
    while (m.left() > 0) {
      std::string k = m.str();
      out[k] = m.str();
    }
    return out;
  }
  std::map<std::uint16_t, std::uint64_t> countMap() {
    const std::uint32_t len = u32();
    require(len % 10 == 0, "Map<uint16, uint64> of " + std::to_string(len) + " bytes");
    std::map<std::uint16_t, std::uint64_t> out;
    for (std::uint32_t i = 0; i < len / 10; ++i) {
      const std::uint16_t k = u16();
      out[k] = u64();
    }
    return out;
  }

 private:
  void need(std::size_t k) const {
    if (k > n_ - pos_) throw Truncated("truncated at byte " + std::to_string(pos_));
  }
  const std::uint8_t* p_;
  std::size_t n_;
  std::size_t pos_ = 0;
};

constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};

struct ReadSchema {
  std::string name, encoding, data;
  bool operator==(const ReadSchema& o) const {
    return name == o.name && encoding == o.encoding && data == o.data;
  }
};
struct ReadChannel {
  std::uint16_t schema_id = 0;
  std::string topic, encoding;
  std::map<std::string, std::string> metadata;
  bool operator==(const ReadChannel& o) const {
    return schema_id == o.schema_id && topic == o.topic && encoding == o.encoding &&
           metadata == o.metadata;
  }
};
struct ReadMessage {
  std::uint16_t channel = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0, publish_time = 0;
  Bytes data;
};
struct ReadChunk {
  std::uint64_t offset = 0, length = 0, start_time = 0, end_time = 0;
  std::uint64_t uncompressed_size = 0, compressed_size = 0;
  std::string compression;
  std::size_t messages = 0;  // in the chunk
  // The Message Index records after the chunk: channel -> their offset in the file.
  std::map<std::uint16_t, std::uint64_t> index_offsets;
  std::uint64_t index_length = 0;
  // What the chunk holds: channel -> (log_time, offset in the uncompressed records).
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> expected_index;
};
struct ReadChunkIndex {
  std::uint64_t start_time, end_time, offset, length;
  std::map<std::uint16_t, std::uint64_t> index_offsets;
  std::uint64_t index_length;
  std::string compression;
  std::uint64_t compressed_size, uncompressed_size;
};
struct ReadStatistics {
  std::uint64_t message_count;
  std::uint16_t schema_count;
  std::uint32_t channel_count, attachment_count, metadata_count, chunk_count;
  std::uint64_t start_time, end_time;
  std::map<std::uint16_t, std::uint64_t> channel_counts;
};
struct ReadFile {
  std::string profile, library;
  std::map<std::uint16_t, ReadSchema> schemas;    // data section
  std::map<std::uint16_t, ReadChannel> channels;  // data section
  std::vector<ReadMessage> messages;
  std::vector<ReadChunk> chunks;
  bool data_end = false;
  // The summary.
  std::map<std::uint16_t, ReadSchema> summary_schemas;
  std::map<std::uint16_t, ReadChannel> summary_channels;
  std::optional<ReadStatistics> statistics;
  std::vector<ReadChunkIndex> chunk_indexes;
  std::map<std::uint8_t, std::pair<std::uint64_t, std::uint64_t>> summary_offsets;
  bool footer = false;
};

enum class Mode {
  kComplete,   // every record through the Footer and the trailing magic, all indexes checked
  kNoSummary,  // stop at the first incomplete record (a recorder killed mid-file)
};

Bytes decompress(const std::string& compression, const Bytes& in, std::uint64_t size) {
  Bytes out(size);
  if (compression.empty()) {
    require(in.size() == size, "uncompressed chunk of " + std::to_string(in.size()) +
                                   " bytes, uncompressed_size " + std::to_string(size));
    return in;
  }
  if (compression == "zstd") {
    const std::size_t n = ZSTD_decompress(out.data(), out.size(), in.data(), in.size());
    require(!ZSTD_isError(n) && n == size, "zstd chunk");
    return out;
  }
  require(compression == "lz4", "compression '" + compression + "'");
  LZ4F_dctx* ctx = nullptr;
  require(!LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION)), "lz4 context");
  std::size_t done = 0, used = 0;
  std::size_t ret = 1;
  while (ret != 0 && used < in.size()) {
    std::size_t dst = out.size() - done, src = in.size() - used;
    ret = LZ4F_decompress(ctx, out.data() + done, &dst, in.data() + used, &src, nullptr);
    if (LZ4F_isError(ret)) break;
    done += dst;
    used += src;
  }
  LZ4F_freeDecompressionContext(ctx);
  require(!LZ4F_isError(ret) && ret == 0 && done == size && used == in.size(), "lz4 chunk");
  return out;
}

void addSchema(std::map<std::uint16_t, ReadSchema>& m, Cursor& c) {
  const std::uint16_t id = c.u16();
  ReadSchema s;
  s.name = c.str();
  s.encoding = c.str();
  s.data = c.str();
  require(id != 0, "schema id 0");
  const auto it = m.find(id);
  require(it == m.end() || it->second == s, "schema " + std::to_string(id) + " differs");
  m[id] = s;
}

void addChannel(std::map<std::uint16_t, ReadChannel>& m,
                const std::map<std::uint16_t, ReadSchema>& schemas, Cursor& c) {
  const std::uint16_t id = c.u16();
  ReadChannel ch;
  ch.schema_id = c.u16();
  ch.topic = c.str();
  ch.encoding = c.str();
  ch.metadata = c.stringMap();
  require(ch.schema_id == 0 || schemas.count(ch.schema_id) == 1,
          "channel " + std::to_string(id) + " before its schema " + std::to_string(ch.schema_id));
  const auto it = m.find(id);
  require(it == m.end() || it->second == ch, "channel " + std::to_string(id) + " differs");
  m[id] = ch;
}

// The records of a chunk: Schema, Channel and Message.
void readChunkRecords(ReadFile& f, ReadChunk& chunk, std::vector<ReadMessage>& out,
                      const Bytes& records) {
  Cursor c(records.data(), records.size());
  while (c.left() > 0) {
    const std::uint64_t at = c.pos();
    const std::uint8_t op = c.u8();
    const std::uint64_t len = c.u64();
    const Bytes body = c.bytes(len);
    Cursor r(body.data(), body.size());
    if (op == 0x03) {
      addSchema(f.schemas, r);
    } else if (op == 0x04) {
      addChannel(f.channels, f.schemas, r);
    } else if (op == 0x05) {
      ReadMessage m;
      m.channel = r.u16();
      m.sequence = r.u32();
      m.log_time = r.u64();
      m.publish_time = r.u64();
      m.data = r.bytes(r.left());
      require(f.channels.count(m.channel) == 1,
              "message on channel " + std::to_string(m.channel) + " before its Channel record");
      chunk.expected_index[m.channel].emplace_back(m.log_time, at);
      out.push_back(std::move(m));
    }
  }
}

ReadFile readMcap(const Bytes& file, Mode mode) {
  const bool complete = mode == Mode::kComplete;
  ReadFile f;
  require(file.size() >= 8 && std::equal(kMagic, kMagic + 8, file.begin()), "leading magic");
  Cursor c(file.data(), file.size());
  c.bytes(8);
  bool first = true;
  constexpr std::size_t kNone = ~std::size_t{0};
  std::size_t open_chunk = kNone;  // the chunk whose Message Index records may follow
  std::optional<std::uint64_t> summary_start;
  std::uint8_t last_summary_op = 0;
  std::set<std::uint8_t> summary_groups;
  std::uint64_t footer_at = 0;
  std::uint64_t summary_offset_at = 0;  // the first Summary Offset record
  // Checks that every channel of the chunk just read had its Message Index.
  auto closeChunk = [&]() {
    if (open_chunk == kNone) return;
    ReadChunk& ch = f.chunks[open_chunk];
    for (const auto& [channel, entries] : ch.expected_index) {
      require(ch.index_offsets.count(channel) == 1, "chunk at " + std::to_string(ch.offset) +
                                                        ": no Message Index for channel " +
                                                        std::to_string(channel));
    }
    open_chunk = kNone;
  };
  while (true) {
    const std::uint64_t at = c.pos();
    std::uint8_t op = 0;
    Bytes body;
    try {
      op = c.u8();
      body = c.bytes(c.u64());
    } catch (const Truncated&) {
      if (complete) throw;
      break;  // the file ends inside this record
    }
    const std::uint64_t record_length = c.pos() - at;
    Cursor r(body.data(), body.size());
    require(!first || op == 0x01, "first record opcode " + std::to_string(op));
    if (op != 0x07) closeChunk();
    if (first) {
      f.profile = r.str();
      f.library = r.str();
      first = false;
      continue;
    }
    if (op == 0x02) {  // Footer
      require(body.size() == 20, "footer of " + std::to_string(body.size()) + " bytes");
      f.footer = true;
      footer_at = at;
      const std::uint64_t start = r.u64();
      const std::uint64_t offset_start = r.u64();
      const std::uint32_t crc = r.u32();
      if (complete) {
        require(c.left() == 8 && std::equal(kMagic, kMagic + 8, c.here()), "trailing magic");
      }
      require(summary_start && start == *summary_start, "footer summary_start");
      if (crc != 0) {
        require(crc == zcrc(file.data() + start, footer_at + 1 + 8 + 16 - start), "summary_crc");
      }
      require(offset_start == summary_offset_at, "footer summary_offset_start");
      break;
    }
    if (!f.data_end) {
      if (op == 0x03) {
        addSchema(f.schemas, r);
      } else if (op == 0x04) {
        addChannel(f.channels, f.schemas, r);
      } else if (op == 0x06) {
        ReadChunk ch;
        ch.offset = at;
        ch.length = record_length;
        ch.start_time = r.u64();
        ch.end_time = r.u64();
        ch.uncompressed_size = r.u64();
        const std::uint32_t crc = r.u32();
        ch.compression = r.str();
        ch.compressed_size = r.u64();
        const Bytes records =
            decompress(ch.compression, r.bytes(ch.compressed_size), ch.uncompressed_size);
        if (crc != 0) require(crc == zcrc(records.data(), records.size()), "chunk crc");
        std::vector<ReadMessage> ms;
        readChunkRecords(f, ch, ms, records);
        ch.messages = ms.size();
        for (const ReadMessage& m : ms) {
          require(m.log_time >= ch.start_time && m.log_time <= ch.end_time, "chunk time range");
        }
        f.messages.insert(f.messages.end(), ms.begin(), ms.end());
        f.chunks.push_back(std::move(ch));
        open_chunk = f.chunks.size() - 1;
      } else if (op == 0x07) {
        require(open_chunk != kNone, "Message Index not after a chunk");
        ReadChunk& ch = f.chunks[open_chunk];
        const std::uint16_t channel = r.u16();
        const std::uint32_t len = r.u32();
        require(len % 16 == 0, "Message Index array of " + std::to_string(len) + " bytes");
        std::vector<std::pair<std::uint64_t, std::uint64_t>> entries;
        for (std::uint32_t i = 0; i < len / 16; ++i) {
          const std::uint64_t t = r.u64();
          entries.emplace_back(t, r.u64());
        }
        require(entries == ch.expected_index[channel],
                "Message Index of channel " + std::to_string(channel));
        require(ch.index_offsets.count(channel) == 0, "two Message Index records");
        ch.index_offsets[channel] = at;
        ch.index_length += record_length;
      } else if (op == 0x0F) {
        const std::uint32_t crc = r.u32();
        if (crc != 0) require(crc == zcrc(file.data(), at), "data_section_crc");
        f.data_end = true;
        summary_start = c.pos();
      } else {
        require(op != 0x05, "message outside a chunk");
      }
      continue;
    }
    // The summary: records grouped by opcode.
    if (op != last_summary_op) {
      require(summary_groups.insert(op).second,
              "summary opcode " + std::to_string(op) + " in two groups");
      last_summary_op = op;
    }
    if (op == 0x03) {
      addSchema(f.summary_schemas, r);
    } else if (op == 0x04) {
      addChannel(f.summary_channels, f.summary_schemas, r);
    } else if (op == 0x0B) {
      require(!f.statistics, "two Statistics records");
      ReadStatistics s;
      s.message_count = r.u64();
      s.schema_count = r.u16();
      s.channel_count = r.u32();
      s.attachment_count = r.u32();
      s.metadata_count = r.u32();
      s.chunk_count = r.u32();
      s.start_time = r.u64();
      s.end_time = r.u64();
      s.channel_counts = r.countMap();
      f.statistics = s;
    } else if (op == 0x08) {
      ReadChunkIndex x;
      x.start_time = r.u64();
      x.end_time = r.u64();
      x.offset = r.u64();
      x.length = r.u64();
      x.index_offsets = r.countMap();
      x.index_length = r.u64();
      x.compression = r.str();
      x.compressed_size = r.u64();
      x.uncompressed_size = r.u64();
      f.chunk_indexes.push_back(x);
    } else if (op == 0x0E) {
      if (summary_offset_at == 0) summary_offset_at = at;
      const std::uint8_t group = r.u8();
      const std::uint64_t start = r.u64();
      f.summary_offsets[group] = {start, r.u64()};
    }
  }
  if (!complete) return f;

  // What only a complete file has.
  require(f.data_end && f.footer && f.statistics, "Data End, Statistics and Footer");
  require(f.summary_schemas == f.schemas, "summary schemas");
  require(f.summary_channels == f.channels, "summary channels");
  const ReadStatistics& s = *f.statistics;
  require(s.message_count == f.messages.size(), "Statistics message_count");
  require(s.schema_count == f.schemas.size() && s.channel_count == f.channels.size(),
          "Statistics schema_count, channel_count");
  require(s.chunk_count == f.chunks.size(), "Statistics chunk_count");
  std::map<std::uint16_t, std::uint64_t> counts;
  std::uint64_t lo = ~0ULL, hi = 0;
  for (const ReadMessage& m : f.messages) {
    ++counts[m.channel];
    lo = std::min(lo, m.log_time);
    hi = std::max(hi, m.log_time);
  }
  require(s.channel_counts == counts, "Statistics channel_message_counts");
  if (!f.messages.empty()) require(s.start_time == lo && s.end_time == hi, "Statistics times");
  require(f.chunk_indexes.size() == f.chunks.size(), "one Chunk Index per chunk");
  for (std::size_t i = 0; i < f.chunks.size(); ++i) {
    const ReadChunk& ch = f.chunks[i];
    const ReadChunkIndex& x = f.chunk_indexes[i];
    const std::string n = "Chunk Index " + std::to_string(i);
    require(x.offset == ch.offset && x.length == ch.length, n + " offset/length");
    require(file[x.offset] == 0x06, n + " does not point at a Chunk record");
    require(x.start_time == ch.start_time && x.end_time == ch.end_time, n + " times");
    require(x.index_offsets == ch.index_offsets && x.index_length == ch.index_length,
            n + " message_index_offsets/length");
    for (const auto& [channel, off] : x.index_offsets) {
      require(file[off] == 0x07 && file[off + 9] == (channel & 0xFF) &&
                  file[off + 10] == (channel >> 8),
              n + " message index offset of channel " + std::to_string(channel));
    }
    require(x.compression == ch.compression && x.compressed_size == ch.compressed_size &&
                x.uncompressed_size == ch.uncompressed_size,
            n + " compression and sizes");
  }
  // Each Summary Offset covers its group: walk the group's records from group_start.
  for (const auto& [group, range] : f.summary_offsets) {
    Cursor g(file.data() + range.first, range.second);
    while (g.left() > 0) {
      require(g.u8() == group, "Summary Offset group " + std::to_string(group));
      g.bytes(g.u64());
    }
  }
  for (std::uint8_t op : summary_groups) {
    require(op == 0x0E || f.summary_offsets.count(op) == 1,
            "no Summary Offset for group " + std::to_string(op));
  }
  return f;
}

// ---------------------------------------------------------------------------------------
// Helpers.

Bytes readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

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
