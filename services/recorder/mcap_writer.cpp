#include "recorder/mcap_writer.hpp"

#include <fcntl.h>
#include <lz4frame.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <utility>

namespace flexarm::recorder {
namespace {

constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};

enum Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kStatistics = 0x0B,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320), as zlib's crc32().
std::array<std::uint32_t, 256> makeCrcTable() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1U) ? 0xEDB88320U ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}

std::uint32_t crc32Update(std::uint32_t crc, const std::uint8_t* p, std::size_t n) {
  static const std::array<std::uint32_t, 256> table = makeCrcTable();
  std::uint32_t c = crc ^ 0xFFFFFFFFU;
  for (std::size_t i = 0; i < n; ++i) c = table[(c ^ p[i]) & 0xFFU] ^ (c >> 8);
  return c ^ 0xFFFFFFFFU;
}

// Little-endian serialization into a byte vector.
void putU8(std::vector<std::uint8_t>& b, std::uint8_t v) { b.push_back(v); }
void putU16(std::vector<std::uint8_t>& b, std::uint16_t v) {
  for (int i = 0; i < 2; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void putU32(std::vector<std::uint8_t>& b, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void putU64(std::vector<std::uint8_t>& b, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void putBytes(std::vector<std::uint8_t>& b, const void* p, std::size_t n) {
  const auto* q = static_cast<const std::uint8_t*>(p);
  b.insert(b.end(), q, q + n);
}
void putString(std::vector<std::uint8_t>& b, const std::string& s) {
  putU32(b, static_cast<std::uint32_t>(s.size()));
  putBytes(b, s.data(), s.size());
}
void patchU32(std::vector<std::uint8_t>& b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void patchU64(std::vector<std::uint8_t>& b, std::size_t at, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

// <opcode><uint64 length> with the length patched by endRecord(b, returned position).
std::size_t beginRecord(std::vector<std::uint8_t>& b, std::uint8_t op) {
  putU8(b, op);
  const std::size_t at = b.size();
  putU64(b, 0);
  return at;
}
void endRecord(std::vector<std::uint8_t>& b, std::size_t at) { patchU64(b, at, b.size() - at - 8); }

// Map<string, string> / Map<uint16, uint64>: uint32 byte length, then the entries.
void putStringMap(std::vector<std::uint8_t>& b, const std::map<std::string, std::string>& m) {
  const std::size_t at = b.size();
  putU32(b, 0);
  for (const auto& [k, v] : m) {
    putString(b, k);
    putString(b, v);
  }
  patchU32(b, at, static_cast<std::uint32_t>(b.size() - at - 4));
}
void putCountMap(std::vector<std::uint8_t>& b, const std::map<std::uint16_t, std::uint64_t>& m) {
  putU32(b, static_cast<std::uint32_t>(m.size() * 10));
  for (const auto& [k, v] : m) {
    putU16(b, k);
    putU64(b, v);
  }
}

void putSchema(std::vector<std::uint8_t>& b, std::uint16_t id, const std::string& name,
               const std::string& encoding, const std::string& data) {
  const std::size_t at = beginRecord(b, kSchema);
  putU16(b, id);
  putString(b, name);
  putString(b, encoding);
  putString(b, data);  // uint32 length-prefixed bytes
  endRecord(b, at);
}

void putChannel(std::vector<std::uint8_t>& b, std::uint16_t id, std::uint16_t schema_id,
                const std::string& topic, const std::string& encoding,
                const std::map<std::string, std::string>& metadata) {
  const std::size_t at = beginRecord(b, kChannel);
  putU16(b, id);
  putU16(b, schema_id);
  putString(b, topic);
  putString(b, encoding);
  putStringMap(b, metadata);
  endRecord(b, at);
}

std::runtime_error ioError(const std::string& what, const std::string& path, int err) {
  return std::runtime_error("mcap: " + what + " " + path + ": " + std::strerror(err) + " (errno " +
                            std::to_string(err) + ")");
}

// Compresses `in` into `out` (resized to the compressed size). Throws std::runtime_error.
void compress(McapCompression c, const std::vector<std::uint8_t>& in,
              std::vector<std::uint8_t>& out) {
  if (c == McapCompression::kZstd) {
    out.resize(ZSTD_compressBound(in.size()));
    const std::size_t n =
        ZSTD_compress(out.data(), out.size(), in.data(), in.size(), ZSTD_CLEVEL_DEFAULT);
    if (ZSTD_isError(n)) {
      throw std::runtime_error(std::string("mcap: zstd: ") + ZSTD_getErrorName(n));
    }
    out.resize(n);
  } else {  // kLz4: one LZ4 frame with the content size
    LZ4F_preferences_t prefs;
    std::memset(&prefs, 0, sizeof prefs);
    prefs.frameInfo.contentSize = in.size();
    out.resize(LZ4F_compressFrameBound(in.size(), &prefs));
    const std::size_t n = LZ4F_compressFrame(out.data(), out.size(), in.data(), in.size(), &prefs);
    if (LZ4F_isError(n)) {
      throw std::runtime_error(std::string("mcap: lz4: ") + LZ4F_getErrorName(n));
    }
    out.resize(n);
  }
}

}  // namespace

const char* mcapCompressionName(McapCompression c) noexcept {
  switch (c) {
    case McapCompression::kZstd:
      return "zstd";
    case McapCompression::kLz4:
      return "lz4";
    case McapCompression::kNone:
      break;
  }
  return "";
}

McapCompression parseMcapCompression(const std::string& name) {
  if (name == "none") return McapCompression::kNone;
  if (name == "zstd") return McapCompression::kZstd;
  if (name == "lz4") return McapCompression::kLz4;
  throw std::invalid_argument("mcap: compression '" + name + "' is not none, zstd or lz4");
}

McapWriter::McapWriter(const std::string& path, McapOptions options)
    : path_(path), options_(std::move(options)) {
  if (options_.chunk_size == 0) throw std::invalid_argument("mcap: chunk_size 0 (must be >= 1)");
  if (path_.empty()) throw std::invalid_argument("mcap: empty path");
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd_ < 0) throw ioError("cannot create", path_, errno);
  out_.clear();
  putBytes(out_, kMagic, sizeof kMagic);
  const std::size_t at = beginRecord(out_, kHeader);
  putString(out_, options_.profile);
  putString(out_, options_.library);
  endRecord(out_, at);
  try {
    writeAll(out_);
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

McapWriter::~McapWriter() {
  try {
    close();
  } catch (...) {
    if (fd_ >= 0) ::close(fd_);
  }
}

void McapWriter::requireOpen(const char* what) const {
  if (fd_ < 0) throw std::logic_error(std::string("mcap: ") + what + " after close() of " + path_);
}

void McapWriter::writeAll(const std::vector<std::uint8_t>& bytes) {
  const std::uint8_t* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = ::write(fd_, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw ioError("cannot write", path_, errno);
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  file_crc_ = crc32Update(file_crc_, bytes.data(), bytes.size());
  offset_ += bytes.size();
}

void McapWriter::sync() {
  if (::fsync(fd_) != 0) throw ioError("cannot fsync", path_, errno);
}

std::uint16_t McapWriter::addSchema(const std::string& name, const std::string& encoding,
                                    const std::string& data) {
  requireOpen("addSchema");
  if (name.empty()) throw std::invalid_argument("mcap: schema with an empty name");
  if (encoding.empty() && !data.empty()) {
    throw std::invalid_argument("mcap: schema '" + name + "' without encoding has " +
                                std::to_string(data.size()) + " bytes of data (must be 0)");
  }
  if (schemas_.size() >= 65535) {
    throw std::invalid_argument("mcap: schema '" + name + "': already 65535 schemas");
  }
  const auto id = static_cast<std::uint16_t>(schemas_.size() + 1);
  out_.clear();
  putSchema(out_, id, name, encoding, data);
  writeAll(out_);
  schemas_.push_back({name, encoding, data});
  return id;
}

std::uint16_t McapWriter::addChannel(std::uint16_t schema_id, const std::string& topic,
                                     const std::string& message_encoding,
                                     const std::map<std::string, std::string>& metadata) {
  requireOpen("addChannel");
  if (schema_id > schemas_.size()) {
    throw std::invalid_argument("mcap: channel '" + topic + "': unknown schema id " +
                                std::to_string(schema_id) + " (" + std::to_string(schemas_.size()) +
                                " schemas)");
  }
  if (topic.empty()) throw std::invalid_argument("mcap: channel with an empty topic");
  if (message_encoding.empty()) {
    throw std::invalid_argument("mcap: channel '" + topic + "' with an empty message_encoding");
  }
  if (channels_.size() >= 65535) {
    throw std::invalid_argument("mcap: channel '" + topic + "': already 65535 channels");
  }
  const auto id = static_cast<std::uint16_t>(channels_.size() + 1);
  out_.clear();
  putChannel(out_, id, schema_id, topic, message_encoding, metadata);
  writeAll(out_);
  channels_.push_back({schema_id, topic, message_encoding, metadata});
  return id;
}

void McapWriter::write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
                       std::uint64_t publish_time_ns, const std::uint8_t* data, std::size_t size) {
  requireOpen("write");
  if (channel_id == 0 || channel_id > channels_.size()) {
    throw std::invalid_argument("mcap: message on unknown channel id " +
                                std::to_string(channel_id) + " (" +
                                std::to_string(channels_.size()) + " channels)");
  }
  if (data == nullptr && size > 0) {
    throw std::invalid_argument("mcap: message of " + std::to_string(size) +
                                " bytes from a null pointer");
  }
  if (size > 0xFFFFFFFFULL) {
    throw std::invalid_argument("mcap: message of " + std::to_string(size) +
                                " bytes (at most 4294967295)");
  }
  const std::uint64_t at_offset = chunk_.size();
  const std::size_t at = beginRecord(chunk_, kMessage);
  putU16(chunk_, channel_id);
  putU32(chunk_, sequence);
  putU64(chunk_, log_time_ns);
  putU64(chunk_, publish_time_ns);
  if (size > 0) putBytes(chunk_, data, size);
  endRecord(chunk_, at);

  if (chunk_index_.empty()) {
    chunk_start_ = chunk_end_ = log_time_ns;
  } else {
    chunk_start_ = std::min(chunk_start_, log_time_ns);
    chunk_end_ = std::max(chunk_end_, log_time_ns);
  }
  chunk_index_[channel_id].emplace_back(log_time_ns, at_offset);
  if (message_count_ == 0) {
    start_time_ = end_time_ = log_time_ns;
  } else {
    start_time_ = std::min(start_time_, log_time_ns);
    end_time_ = std::max(end_time_, log_time_ns);
  }
  ++message_count_;
  ++channel_counts_[channel_id];

  if (chunk_.size() >= options_.chunk_size) flushChunk();
}

void McapWriter::flushChunk() {
  requireOpen("flushChunk");
  if (chunk_.empty()) return;
  const std::uint32_t crc = crc32Update(0, chunk_.data(), chunk_.size());
  const std::vector<std::uint8_t>* records = &chunk_;
  if (options_.compression != McapCompression::kNone) {
    compress(options_.compression, chunk_, packed_);
    records = &packed_;
  }
  const std::string compression = mcapCompressionName(options_.compression);

  ChunkIndex ix{};
  ix.start_time = chunk_start_;
  ix.end_time = chunk_end_;
  ix.offset = offset_;
  ix.compressed_size = records->size();
  ix.uncompressed_size = chunk_.size();

  out_.clear();
  const std::size_t at = beginRecord(out_, kChunk);
  putU64(out_, chunk_start_);
  putU64(out_, chunk_end_);
  putU64(out_, chunk_.size());
  putU32(out_, crc);
  putString(out_, compression);
  putU64(out_, records->size());
  putBytes(out_, records->data(), records->size());
  endRecord(out_, at);
  ix.length = out_.size();

  // Message Index records: one per channel, Array<Tuple<Timestamp, uint64>>.
  for (const auto& [channel, entries] : chunk_index_) {
    ix.message_index_offsets[channel] = offset_ + out_.size();
    const std::size_t mi = beginRecord(out_, kMessageIndex);
    putU16(out_, channel);
    putU32(out_, static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& [time, off] : entries) {
      putU64(out_, time);
      putU64(out_, off);
    }
    endRecord(out_, mi);
  }
  ix.message_index_length = out_.size() - ix.length;

  writeAll(out_);
  if (options_.sync_chunks) sync();
  chunks_.push_back(std::move(ix));
  chunk_.clear();
  chunk_index_.clear();
}

void McapWriter::close() {
  if (fd_ < 0) return;
  flushChunk();

  out_.clear();
  std::size_t at = beginRecord(out_, kDataEnd);
  putU32(out_, file_crc_);  // CRC-32 of every byte before this record
  endRecord(out_, at);
  writeAll(out_);

  // The summary, grouped by opcode; a Summary Offset record per group.
  const std::uint64_t summary_start = offset_;
  out_.clear();
  std::vector<std::uint8_t> offsets;
  auto group = [&](std::uint8_t op, std::size_t begin) {
    if (out_.size() == begin) return;
    putU8(offsets, kSummaryOffset);
    putU64(offsets, 17);
    putU8(offsets, op);
    putU64(offsets, summary_start + begin);
    putU64(offsets, out_.size() - begin);
  };
  std::size_t begin = out_.size();
  for (std::size_t i = 0; i < schemas_.size(); ++i) {
    const Schema& s = schemas_[i];
    putSchema(out_, static_cast<std::uint16_t>(i + 1), s.name, s.encoding, s.data);
  }
  group(kSchema, begin);
  begin = out_.size();
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    const Channel& c = channels_[i];
    putChannel(out_, static_cast<std::uint16_t>(i + 1), c.schema_id, c.topic, c.message_encoding,
               c.metadata);
  }
  group(kChannel, begin);
  begin = out_.size();
  at = beginRecord(out_, kStatistics);
  putU64(out_, message_count_);
  putU16(out_, static_cast<std::uint16_t>(schemas_.size()));
  putU32(out_, static_cast<std::uint32_t>(channels_.size()));
  putU32(out_, 0);  // attachments
  putU32(out_, 0);  // metadata
  putU32(out_, static_cast<std::uint32_t>(chunks_.size()));
  putU64(out_, start_time_);
  putU64(out_, end_time_);
  putCountMap(out_, channel_counts_);
  endRecord(out_, at);
  group(kStatistics, begin);
  begin = out_.size();
  for (const ChunkIndex& c : chunks_) {
    at = beginRecord(out_, kChunkIndex);
    putU64(out_, c.start_time);
    putU64(out_, c.end_time);
    putU64(out_, c.offset);
    putU64(out_, c.length);
    putCountMap(out_, c.message_index_offsets);
    putU64(out_, c.message_index_length);
    putString(out_, mcapCompressionName(options_.compression));
    putU64(out_, c.compressed_size);
    putU64(out_, c.uncompressed_size);
    endRecord(out_, at);
  }
  group(kChunkIndex, begin);

  const std::uint64_t summary_offset_start = summary_start + out_.size();
  putBytes(out_, offsets.data(), offsets.size());
  // Footer: summary_crc covers the summary, the offsets and the footer up to this field.
  putU8(out_, kFooter);
  putU64(out_, 20);
  putU64(out_, summary_start);
  putU64(out_, offsets.empty() ? 0 : summary_offset_start);
  putU32(out_, crc32Update(0, out_.data(), out_.size()));
  putBytes(out_, kMagic, sizeof kMagic);
  writeAll(out_);
  sync();
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) throw ioError("cannot close", path_, errno);
}

void McapWriter::abandon() noexcept {
  if (fd_ < 0) return;
  ::close(fd_);
  fd_ = -1;
}

std::string nextMcapPath(const std::string& dir, const std::string& base) {
  if (dir.empty()) throw std::invalid_argument("mcap: empty directory");
  if (base.empty() || base.find('/') != std::string::npos) {
    throw std::invalid_argument("mcap: base name '" + base + "' (must be non-empty, no '/')");
  }
  const std::string prefix = (dir.back() == '/' ? dir : dir + "/") + base;
  for (std::uint32_t i = 0; i < 100000; ++i) {
    const std::string p = prefix + (i == 0 ? "" : "." + std::to_string(i)) + ".mcap";
    struct stat st;
    if (::lstat(p.c_str(), &st) != 0) {
      if (errno == ENOENT) return p;
      throw ioError("cannot check", p, errno);
    }
  }
  throw std::runtime_error("mcap: " + prefix + ".mcap .. " + prefix + ".99999.mcap all exist");
}

}  // namespace flexarm::recorder
