#pragma once
// An MCAP reader written from the specification (https://mcap.dev/spec), independent of
// McapWriter, for the tests of the recorder's MCAP files: every record's opcode and length, the
// Header, Schema, Channel and Message records (inside decompressed chunks), the Message Index
// records after each chunk, Data End, the summary (Schema, Channel, Statistics, Chunk Index,
// each group once), the Summary Offset records and the Footer. CRCs are checked with zlib's
// crc32, chunks are decompressed with libzstd and liblz4's frame API.
// readMcap(bytes, Mode::kComplete) checks a whole file and its indexes;
// Mode::kNoSummary reads a file cut anywhere (a killed writer) up to its first incomplete
// record. Malformed files throw std::runtime_error.
#include <lz4frame.h>
#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace flexarm::recorder::mcap_test {

using Bytes = std::vector<std::uint8_t>;

// ---------------------------------------------------------------------------------------
// The reader.

inline std::uint32_t zcrc(const std::uint8_t* p, std::size_t n) {
  return static_cast<std::uint32_t>(::crc32(::crc32(0L, Z_NULL, 0), p, static_cast<uInt>(n)));
}

// Thrown when the bytes end inside a field: the reader without summary stops there.
struct Truncated : std::runtime_error {
  using std::runtime_error::runtime_error;
};

inline void require(bool ok, const std::string& what) {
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

inline constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};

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

inline Bytes decompress(const std::string& compression, const Bytes& in, std::uint64_t size) {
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

inline void addSchema(std::map<std::uint16_t, ReadSchema>& m, Cursor& c) {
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

inline void addChannel(std::map<std::uint16_t, ReadChannel>& m,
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
inline void readChunkRecords(ReadFile& f, ReadChunk& chunk, std::vector<ReadMessage>& out,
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

inline ReadFile readMcap(const Bytes& file, Mode mode) {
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

// The bytes of the file at `path` (none when it cannot be read).
inline Bytes readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

}  // namespace flexarm::recorder::mcap_test
