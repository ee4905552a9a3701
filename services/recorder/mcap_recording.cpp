#include "recorder/mcap_recording.hpp"

#include <filesystem>
#include <stdexcept>
#include <utility>
#include <vector>

#include "dds/topics.hpp"
#include "flexarm_idl/idl_source.hpp"

namespace flexarm::recorder {
namespace {

using eprosima::fastdds::dds::TopicDataType;

template <class T>
std::unique_ptr<TopicDataType> makeType() {
  return std::make_unique<typename dds::IdlType<T>::PubSubType>();
}

// The PubSubType of each IDL topic type, by DDS type name.
std::unique_ptr<TopicDataType> typeNamed(std::string_view name) {
  using Make = std::unique_ptr<TopicDataType> (*)();
  static const std::vector<std::pair<std::string_view, Make>> kTypes = {
      {dds::IdlType<ilc::SensorSample>::kTypeName, &makeType<ilc::SensorSample>},
      {dds::IdlType<ilc::ActuatorCommand>::kTypeName, &makeType<ilc::ActuatorCommand>},
      {dds::IdlType<ilc::ArmAngleEstimate>::kTypeName, &makeType<ilc::ArmAngleEstimate>},
      {dds::IdlType<ilc::IlcInput>::kTypeName, &makeType<ilc::IlcInput>},
      {dds::IdlType<ilc::PlantTrial>::kTypeName, &makeType<ilc::PlantTrial>},
      {dds::IdlType<ilc::EstimateTrial>::kTypeName, &makeType<ilc::EstimateTrial>},
      {dds::IdlType<ilc::CommandTrial>::kTypeName, &makeType<ilc::CommandTrial>},
      {dds::IdlType<ilc::TrialControl>::kTypeName, &makeType<ilc::TrialControl>},
      {dds::IdlType<ilc::TrialState>::kTypeName, &makeType<ilc::TrialState>},
      {dds::IdlType<ilc::ServiceStatus>::kTypeName, &makeType<ilc::ServiceStatus>},
      {dds::IdlType<ilc::PlantDiagnostics>::kTypeName, &makeType<ilc::PlantDiagnostics>},
  };
  for (const auto& [n, make] : kTypes) {
    if (n == name) return make();
  }
  throw std::logic_error("mcap: no PubSubType for the topic type '" + std::string(name) + "'");
}

}  // namespace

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
    c.type = typeNamed(t.type_name);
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
  // so this is not expected: fastcdr 1 does not even check the IDL bounds when serializing).
  try {
    const std::uint32_t size = c.type->getSerializedSizeProvider(sample)();
    payload_.reserve(size);
    payload_.length = 0;
    if (!c.type->serialize(sample, &payload_)) {
      ++skipped_;
      return;
    }
  } catch (const std::exception&) {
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
