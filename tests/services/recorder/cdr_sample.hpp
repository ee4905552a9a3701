#pragma once
// A message's CDR bytes, as the recorder writes them to run.mcap (the 4-byte encapsulation
// header, then the sample as on the wire), back to the IDL type, through its PubSubType.
// Shared by the McapRecording unit test and the MCAP end-to-end test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "dds/idl_types.hpp"

namespace flexarm::recorder::mcap_test {

// `data` as a T; a failed deserialization is a test failure (EXPECT), and T is then as far as
// it was filled.
template <class T>
T deserialize(const std::vector<std::uint8_t>& data) {
  typename dds::IdlType<T>::PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(data.size()));
  std::copy(data.begin(), data.end(), payload.data);
  payload.length = static_cast<std::uint32_t>(data.size());
  T out;
  EXPECT_TRUE(type.deserialize(&payload, &out));
  return out;
}

}  // namespace flexarm::recorder::mcap_test
