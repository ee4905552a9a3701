#pragma once
// An MCAP file writer (MCAP format version 0, https://mcap.dev/spec), no DDS, no logging.
//
// The file it writes:
//   <Magic><Header>
//   the data section: Schema and Channel records (written as soon as they are added, outside
//   chunks), Chunk records (Message records, compressed with zstd, lz4 or not at all), each
//   followed by one Message Index record per channel with messages in it, then Data End;
//   the summary section: Schema, Channel, Statistics and Chunk Index records, grouped by
//   opcode; one Summary Offset record per group; <Footer><Magic>.
//
// Crash behaviour: a chunk is written with write() as soon as it is complete (and fsync()ed
// with sync_chunks), so a process killed with SIGKILL leaves a file that a reader scanning
// records reads up to its last complete chunk (it has no Data End, summary or footer). The
// constructor refuses an existing file (O_EXCL); nextMcapPath() picks a fresh name.
//
// Limits: 65535 schemas (ids 1 ..), 65535 channels (ids 1 ..), messages of at most 4 GiB - 1.
// Not thread-safe.
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace flexarm::recorder {

enum class McapCompression { kNone, kZstd, kLz4 };

// The Chunk record's compression field: "", "zstd" or "lz4".
const char* mcapCompressionName(McapCompression c) noexcept;

// "none", "zstd" or "lz4"; throws std::invalid_argument naming `name` otherwise.
McapCompression parseMcapCompression(const std::string& name);

struct McapOptions {
  McapCompression compression = McapCompression::kZstd;
  // A chunk is closed once its uncompressed records reach this many bytes; >= 1.
  std::uint64_t chunk_size = 1024 * 1024;
  std::string profile;                       // the Header's profile ("": none)
  std::string library = "flexarm-recorder";  // the Header's library
  bool sync_chunks = true;                   // fsync() after every chunk (close() always does)
};

class McapWriter {
 public:
  // Creates `path` (which must not exist) and writes the magic and the Header.
  // Throws std::invalid_argument for chunk_size 0, std::runtime_error naming the path and
  // errno for I/O errors (among them: the file exists).
  McapWriter(const std::string& path, McapOptions options = {});
  // Calls close() if it was not called; an error there is swallowed (call close() to see it).
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  // A Schema record, written to the data section now. name non-empty; data empty when
  // encoding is empty (no schema). Returns its id, 1 .. 65535.
  // Throws std::invalid_argument naming the value, std::runtime_error on I/O errors.
  std::uint16_t addSchema(const std::string& name, const std::string& encoding,
                          const std::string& data);

  // A Channel record, written to the data section now. schema_id 0 (no schema) or an id
  // from addSchema; topic and message_encoding non-empty. Returns its id, 1 .. 65535.
  // Throws std::invalid_argument naming the value, std::runtime_error on I/O errors.
  std::uint16_t addChannel(std::uint16_t schema_id, const std::string& topic,
                           const std::string& message_encoding,
                           const std::map<std::string, std::string>& metadata = {});

  // A Message record in the open chunk; the chunk is written once it reaches chunk_size.
  // channel_id from addChannel; data points to `size` bytes (may be null when size is 0).
  // Times are nanoseconds (log_time: reception, publish_time: the source timestamp).
  // Throws std::invalid_argument naming the value, std::runtime_error on I/O errors.
  void write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
             std::uint64_t publish_time_ns, const std::uint8_t* data, std::size_t size);

  // Writes the open chunk and its Message Index records (nothing when it is empty).
  void flushChunk();

  // Writes the last chunk, Data End, the summary, the summary offsets and the Footer, then
  // fsync()s and closes the file. A second call does nothing.
  void close();

  // Closes the file without writing anything more: it stays as a writer killed now would
  // leave it (no summary; readable up to its last complete chunk, unless a write failed in
  // the middle of one, which then ends the file). For a writer whose file failed (disk full):
  // close() would write its summary after the bytes of the failed write. Never throws; a
  // second call, or one after close(), does nothing.
  void abandon() noexcept;

  // After any call above: writes after close() or abandon() throw std::logic_error.
  bool closed() const noexcept { return fd_ < 0; }
  const std::string& path() const noexcept { return path_; }
  std::uint64_t bytesWritten() const noexcept { return offset_; }
  std::uint64_t messageCount() const noexcept { return message_count_; }
  std::uint32_t chunkCount() const noexcept { return static_cast<std::uint32_t>(chunks_.size()); }

 private:
  struct Schema {
    std::string name, encoding, data;
  };
  struct Channel {
    std::uint16_t schema_id;
    std::string topic, message_encoding;
    std::map<std::string, std::string> metadata;
  };
  struct ChunkIndex {
    std::uint64_t start_time, end_time, offset, length;
    std::map<std::uint16_t, std::uint64_t> message_index_offsets;
    std::uint64_t message_index_length, compressed_size, uncompressed_size;
  };

  void requireOpen(const char* what) const;
  void writeAll(const std::vector<std::uint8_t>& bytes);
  void sync();

  std::string path_;
  McapOptions options_;
  int fd_ = -1;
  std::uint64_t offset_ = 0;    // bytes written so far
  std::uint32_t file_crc_ = 0;  // CRC-32 of those bytes (Data End's data_section_crc)

  std::vector<Schema> schemas_;    // id i + 1
  std::vector<Channel> channels_;  // id i + 1

  // The open chunk: its records, log time range and per channel (log_time, offset) pairs.
  std::vector<std::uint8_t> chunk_;
  std::uint64_t chunk_start_ = 0, chunk_end_ = 0;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index_;

  std::vector<ChunkIndex> chunks_;
  std::vector<std::uint8_t> out_, packed_;  // reused buffers
  std::uint64_t message_count_ = 0, start_time_ = 0, end_time_ = 0;
  std::map<std::uint16_t, std::uint64_t> channel_counts_;
};

// The first of dir/base.mcap, dir/base.1.mcap, dir/base.2.mcap, ... that does not exist.
// base non-empty without '/'. Throws std::invalid_argument naming the value, std::runtime_error
// naming the path and errno when a name cannot be checked.
std::string nextMcapPath(const std::string& dir, const std::string& base = "run");

}  // namespace flexarm::recorder
