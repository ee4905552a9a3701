// Compile-time facts about the IDL types (idl/flexarm.idl) and their registration.
//
// IdlType<T> maps a generated type to its PubSubType and DDS type name. It is defined only
// for the IDL's top-level structs, so Writer<T>/Reader<T> of any other type does not compile.
#pragma once

#include <string_view>

#include "flexarm_idl/flexarm.h"
#include "flexarm_idl/flexarmPubSubTypes.h"

namespace eprosima::fastdds::dds {
class DomainParticipant;
}

namespace flexarm::dds {

template <class T>
struct IdlType;  // Defined below for each topic type of the IDL only.

#define FLEXARM_DDS_IDL_TYPE(Type)                               \
  template <>                                                    \
  struct IdlType<ilc::Type> {                                    \
    using PubSubType = ilc::Type##PubSubType;                    \
    static constexpr std::string_view kTypeName = "ilc::" #Type; \
  }

FLEXARM_DDS_IDL_TYPE(SensorSample);
FLEXARM_DDS_IDL_TYPE(ActuatorCommand);
FLEXARM_DDS_IDL_TYPE(ArmAngleEstimate);
FLEXARM_DDS_IDL_TYPE(IlcInput);
FLEXARM_DDS_IDL_TYPE(PlantTrial);
FLEXARM_DDS_IDL_TYPE(EstimateTrial);
FLEXARM_DDS_IDL_TYPE(CommandTrial);
FLEXARM_DDS_IDL_TYPE(TrialControl);
FLEXARM_DDS_IDL_TYPE(TrialState);
FLEXARM_DDS_IDL_TYPE(ServiceStatus);
FLEXARM_DDS_IDL_TYPE(PlantDiagnostics);

#undef FLEXARM_DDS_IDL_TYPE

// Registers the IDL's type objects with the process-wide type factory (once per process;
// later calls do nothing). Needed by tools that discover types dynamically. Must run before
// the process's first DomainParticipant is created (DdsParticipant does so): Fast DDS's type
// factory is not thread-safe and discovery threads read it. Never throws.
void register_idl_type_objects() noexcept;

// Registers every topic type of the IDL with `participant`, under its kTypeName.
// Throws std::runtime_error naming the type if Fast DDS refuses one.
void register_idl_types(eprosima::fastdds::dds::DomainParticipant& participant);

}  // namespace flexarm::dds
