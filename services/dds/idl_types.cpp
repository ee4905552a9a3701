#include "dds/idl_types.hpp"

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <mutex>
#include <stdexcept>
#include <string>

#include "flexarm_idl/flexarmTypeObject.h"

namespace flexarm::dds {

namespace {

template <class T>
void register_one(eprosima::fastdds::dds::DomainParticipant& participant) {
  using Traits = IdlType<T>;
  const std::string name(Traits::kTypeName);
  eprosima::fastdds::dds::TypeSupport type(new typename Traits::PubSubType());
  // Discovery announces the type object (fastddsgen -typeobject), which Fast DDS tools decode
  // dynamically, but not the XTypes TypeInformation: Fast DDS 2.9 encodes it in a form other
  // vendors reject (Cyclone DDS 0.10 drops the whole endpoint as "invalid qos/parameters").
  type->auto_fill_type_information(false);
  type->auto_fill_type_object(true);
  if (type.get_type_name() != name) {
    throw std::runtime_error("IDL type name mismatch: generated '" + type.get_type_name() +
                             "', expected '" + name + "'");
  }
  if (type.register_type(&participant, name) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("cannot register DDS type '" + name + "'");
  }
}

}  // namespace

void register_idl_type_objects() noexcept {
  static std::once_flag once;
  std::call_once(once, [] { registerflexarmTypes(); });
}

void register_idl_types(eprosima::fastdds::dds::DomainParticipant& participant) {
  register_idl_type_objects();
  register_one<ilc::SensorSample>(participant);
  register_one<ilc::ActuatorCommand>(participant);
  register_one<ilc::ArmAngleEstimate>(participant);
  register_one<ilc::IlcInput>(participant);
  register_one<ilc::PlantTrial>(participant);
  register_one<ilc::EstimateTrial>(participant);
  register_one<ilc::CommandTrial>(participant);
  register_one<ilc::TrialControl>(participant);
  register_one<ilc::TrialState>(participant);
  register_one<ilc::ServiceStatus>(participant);
  register_one<ilc::PlantDiagnostics>(participant);
}

}  // namespace flexarm::dds
