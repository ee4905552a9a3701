#pragma once
// A std::chrono timeout as the Fast DDS Duration_t that its blocking calls take.
#include <fastdds/rtps/common/Time_t.h>

#include <algorithm>
#include <chrono>
#include <cstdint>

namespace flexarm::dds::detail {

// A negative timeout is zero. Never throws.
inline eprosima::fastrtps::Duration_t to_duration(std::chrono::milliseconds timeout) noexcept {
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                      std::max(timeout, std::chrono::milliseconds(0)))
                      .count();
  return eprosima::fastrtps::Duration_t(static_cast<std::int32_t>(ns / 1000000000),
                                        static_cast<std::uint32_t>(ns % 1000000000));
}

}  // namespace flexarm::dds::detail
