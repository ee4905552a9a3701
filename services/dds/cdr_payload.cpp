#include "dds/cdr_payload.hpp"

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "dds/idl_types.hpp"

namespace flexarm::dds {
namespace {

using eprosima::fastdds::dds::TopicDataType;

template <class T>
std::unique_ptr<TopicDataType> makeType() {
  return std::make_unique<typename IdlType<T>::PubSubType>();
}

}  // namespace

std::unique_ptr<TopicDataType> make_pub_sub_type(std::string_view type_name) {
  using Make = std::unique_ptr<TopicDataType> (*)();
  static const std::vector<std::pair<std::string_view, Make>> kTypes = {
      {IdlType<ilc::SensorSample>::kTypeName, &makeType<ilc::SensorSample>},
      {IdlType<ilc::ActuatorCommand>::kTypeName, &makeType<ilc::ActuatorCommand>},
      {IdlType<ilc::ArmAngleEstimate>::kTypeName, &makeType<ilc::ArmAngleEstimate>},
      {IdlType<ilc::IlcInput>::kTypeName, &makeType<ilc::IlcInput>},
      {IdlType<ilc::PlantTrial>::kTypeName, &makeType<ilc::PlantTrial>},
      {IdlType<ilc::EstimateTrial>::kTypeName, &makeType<ilc::EstimateTrial>},
      {IdlType<ilc::CommandTrial>::kTypeName, &makeType<ilc::CommandTrial>},
      {IdlType<ilc::TrialControl>::kTypeName, &makeType<ilc::TrialControl>},
      {IdlType<ilc::TrialState>::kTypeName, &makeType<ilc::TrialState>},
      {IdlType<ilc::ServiceStatus>::kTypeName, &makeType<ilc::ServiceStatus>},
      {IdlType<ilc::PlantDiagnostics>::kTypeName, &makeType<ilc::PlantDiagnostics>},
  };
  for (const auto& [name, make] : kTypes) {
    if (name == type_name) return make();
  }
  throw std::invalid_argument("no PubSubType for the topic type '" + std::string(type_name) + "'");
}

bool serialize_sample(TopicDataType& type, void* sample,
                      eprosima::fastrtps::rtps::SerializedPayload_t& payload) noexcept {
  // fastcdr 1 does not check the IDL's bounds when serializing; a refusal is not expected
  // for a sample Fast DDS deserialized, but is reported rather than thrown.
  try {
    const std::uint32_t size = type.getSerializedSizeProvider(sample)();
    payload.reserve(size);
    payload.length = 0;
    return type.serialize(sample, &payload);
  } catch (...) {
    return false;
  }
}

}  // namespace flexarm::dds
