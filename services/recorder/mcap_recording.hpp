#pragma once
// McapRecording: the recorder's MCAP file (run.mcap), as DDS Record & Replay writes one.
//
// The file, from the constructor on: one Schema per IDL topic type (encoding "omgidl", name
// the DDS type name, e.g. "ilc::SensorSample", data the text of idl/flexarm.idl) and one
// Channel per topic of dds::all_topics() (the topic name as on the wire, e.g. "flexarm/sensor",
// message encoding "cdr"). Each message is the sample serialized by the type's PubSubType, as
// Fast DDS puts it on the wire: the 4-byte encapsulation header, then XCDR1 little-endian.
// sequence counts the messages of each channel from 1; log_time is the reception, publish_time
// the writer's source timestamp (ns since the Unix epoch; the reception when there is none).
//
// I/O errors (disk full, ...) never leave the class: the first one is kept (error()), the file
// is abandoned as a killed writer would leave it (McapWriter::abandon()) and every later call
// does nothing. The caller logs error() once and goes on without MCAP.
// Not thread-safe.
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>

#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>

#include "dds/idl_types.hpp"
#include "recorder/mcap_writer.hpp"

namespace flexarm::recorder {

class McapRecording {
 public:
  // Creates `path` (which must not exist; see nextMcapPath()) and writes the schemas and the
  // channels. Throws what McapWriter throws: std::runtime_error naming the path and errno
  // (among them: the file exists, the directory is missing), std::invalid_argument for bad
  // options.
  explicit McapRecording(const std::string& path, McapOptions options = {});
  // close(): the last chunk, the summary and the footer.
  ~McapRecording();
  McapRecording(const McapRecording&) = delete;
  McapRecording& operator=(const McapRecording&) = delete;

  // One message on `topic`'s channel; a sample its PubSubType refuses to serialize is counted
  // (skippedCount()) and skipped, the file goes on. Throws std::invalid_argument naming the topic when it is
  // not a system topic of T's type (a programmer error); nothing else (I/O errors: above).
  template <class T>
  void write(std::string_view topic, const T& sample, std::uint64_t log_time_ns,
             std::uint64_t publish_time_ns) {
    // The generated serialize() takes a non-const pointer but only reads the sample.
    writeSample(topic, dds::IdlType<T>::kTypeName, const_cast<T*>(&sample), log_time_ns,
                publish_time_ns);
  }

  // Writes the open chunk (at the end of a trial: a killed recorder loses at most what came
  // after). Never throws.
  void flushChunk() noexcept;

  // Writes the last chunk, Data End, the summary and the footer. A second call does nothing.
  // Never throws.
  void close() noexcept;

  // The first I/O error ("" while there is none); after it nothing more is written.
  const std::string& error() const noexcept { return error_; }
  bool failed() const noexcept { return !error_.empty(); }
  const std::string& path() const noexcept { return path_; }
  // Messages written so far (on every channel; those of the open chunk included).
  std::uint64_t messageCount() const noexcept { return messages_; }
  // Samples their PubSubType refused to serialize, so not written.
  std::uint64_t skippedCount() const noexcept { return skipped_; }
  // Chunks written so far.
  std::uint32_t chunkCount() const noexcept { return writer_->chunkCount(); }

 private:
  struct Channel {
    std::uint16_t id = 0;
    std::string_view type_name;
    std::unique_ptr<eprosima::fastdds::dds::TopicDataType> type;
    std::uint32_t sequence = 0;  // of the last message
  };

  void writeSample(std::string_view topic, std::string_view type_name, void* sample,
                   std::uint64_t log_time_ns, std::uint64_t publish_time_ns);
  // Keeps the first error and abandons the file.
  void fail(const char* what, const std::exception& e) noexcept;

  std::string path_;
  std::unique_ptr<McapWriter> writer_;  // closed() once closed or failed
  std::map<std::string, Channel, std::less<>> channels_;  // by topic name
  eprosima::fastrtps::rtps::SerializedPayload_t payload_;  // reused for every message
  std::string error_;
  std::uint64_t messages_ = 0;
  std::uint64_t skipped_ = 0;
};

// Where the recorder writes its MCAP file for the database `db_path`: the first free name
// (nextMcapPath) of <stem>.mcap, <stem>.1.mcap, ... in the database's directory, e.g. run.db ->
// run.mcap, then run.1.mcap for a restarted recorder. Throws what nextMcapPath() throws.
std::string mcapPathBeside(const std::string& db_path);

}  // namespace flexarm::recorder
