// The IDL's topic types as Fast DDS puts them on the wire: each sample serialized by its
// type's PubSubType, the 4-byte encapsulation header then XCDR1 little-endian. The recorder's
// run.mcap and the bridge's Message Data frames carry exactly these bytes.
#pragma once

#include <memory>
#include <string_view>

#include <fastdds/rtps/common/SerializedPayload.h>
#include <fastdds/dds/topic/TopicDataType.hpp>

namespace flexarm::dds {

// A new PubSubType of the IDL topic type `type_name` (one of IdlType<T>::kTypeName, e.g.
// "ilc::SensorSample"). Throws std::invalid_argument naming the type when the IDL has no topic
// type of that name.
std::unique_ptr<eprosima::fastdds::dds::TopicDataType> make_pub_sub_type(
    std::string_view type_name);

// Serializes `sample`, an object of `type`'s type, into `payload` (grown when too small, its
// length set to the serialized size). Returns false when the PubSubType refuses the sample
// (the payload's contents are then unspecified). `sample` is only read (the generated
// serialize() takes a non-const pointer). Never throws.
bool serialize_sample(eprosima::fastdds::dds::TopicDataType& type, void* sample,
                      eprosima::fastrtps::rtps::SerializedPayload_t& payload) noexcept;

}  // namespace flexarm::dds
