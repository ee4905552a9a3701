#include "recorder/mcap_recording.hpp"

#include <filesystem>
#include <stdexcept>
#include <utility>

#include "dds/cdr_payload.hpp"
#include "dds/topics.hpp"
#include "flexarm_idl/idl_source.hpp"

namespace flexarm::recorder {

McapRecording::McapRecording(const std::string& path, McapOptions options)
    : path_(path), writer_(std::make_unique<McapWriter>(path, std::move(options))) {
  const std::string idl(ilc::idlSource());
  std::map<std::string_view, std::uint16_t> schemas;  // by type name
  for (const dds::TopicSpec& t : dds::all_topics()) {
    auto [it, added] = schemas.emplace(t.type_name, 0);
    if (added) it->second = writer_->addSchema(std::string(t.type_name), "omgidl", idl);
    Channel c;
    c.id = writer_->addChannel(it->second, std::string(t.name), "cdr");
    c.type_name = t.type_name;
    c.type = dds::make_pub_sub_type(t.type_name);
    channels_.emplace(std::string(t.name), std::move(c));
  }
}

McapRecording::~McapRecording() { close(); }

void McapRecording::writeSample(std::string_view topic, std::string_view type_name, void* sample,
                                std::uint64_t log_time_ns, std::uint64_t publish_time_ns) {
  const auto it = channels_.find(topic);
  if (it == channels_.end() || it->second.type_name != type_name) {
    throw std::invalid_argument("mcap: '" + std::string(topic) + "' is no topic of type '" +
                                std::string(type_name) + "'");
  }
  if (writer_->closed()) return;
  Channel& c = it->second;
  // A sample that does not serialize is skipped, the file goes on (Fast DDS deserialized it,
  // so this is not expected).
  if (!dds::serialize_sample(*c.type, sample, payload_)) {
    ++skipped_;
    return;
  }
  try {
    writer_->write(c.id, ++c.sequence, log_time_ns,
                   publish_time_ns != 0 ? publish_time_ns : log_time_ns, payload_.data,
                   payload_.length);
    ++messages_;
  } catch (const std::exception& e) {
    fail("write", e);
  }
}

void McapRecording::flushChunk() noexcept {
  if (writer_->closed()) return;
  try {
    writer_->flushChunk();
  } catch (const std::exception& e) {
    fail("flush", e);
  }
}

void McapRecording::close() noexcept {
  if (writer_->closed()) return;
  try {
    writer_->close();
  } catch (const std::exception& e) {
    fail("close", e);
  }
}

void McapRecording::fail(const char* what, const std::exception& e) noexcept {
  if (error_.empty()) {
    try {
      error_ = std::string(what) + ": " + e.what();
    } catch (...) {
      error_ = what;  // no memory for the message
    }
  }
  writer_->abandon();
}

std::string mcapPathBeside(const std::string& db_path) {
  const std::filesystem::path db(db_path);
  std::string dir = db.parent_path().string();
  if (dir.empty()) dir = ".";
  std::string stem = db.stem().string();
  if (stem.empty()) stem = "run";
  return nextMcapPath(dir, stem);
}

}  // namespace flexarm::recorder
