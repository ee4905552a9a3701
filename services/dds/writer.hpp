// Writer<T>: a typed DataWriter on one topic, with its QoS taken from a data_writer profile.
//
//   DdsParticipant participant(options);
//   Writer<ilc::SensorSample> sensor(participant, topic::kSensor, profile::kLoopWriter);
//   sensor.write(sample);
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "dds/idl_types.hpp"
#include "dds/participant.hpp"

namespace flexarm::dds {

namespace detail {

// The untyped part of Writer<T>: creation, matching, deletion.
class WriterEndpoint {
 public:
  // Throws std::runtime_error when `profile` is not a known data_writer profile (naming it and
  // the profiles file to load) or when Fast DDS cannot create the DataWriter; throws what
  // DdsParticipant::topic throws.
  WriterEndpoint(DdsParticipant& participant, std::string_view topic_name,
                 std::string_view type_name, std::string_view profile);
  ~WriterEndpoint();
  WriterEndpoint(WriterEndpoint&&) noexcept;
  WriterEndpoint& operator=(WriterEndpoint&&) noexcept;
  WriterEndpoint(const WriterEndpoint&) = delete;
  WriterEndpoint& operator=(const WriterEndpoint&) = delete;

  // `sample` points to an object of the topic's type. Never throws.
  bool write(const void* sample) noexcept;
  std::size_t matched() const noexcept;
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout) noexcept;
  std::uint64_t incompatible_qos() const noexcept;
  bool wait_for_matched(std::size_t n, std::chrono::milliseconds timeout) const noexcept;
  const std::string& topic_name() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace detail

// RAII DataWriter for the IDL type T. Non-copyable, movable. The participant's entities stay
// alive as long as the writer does.
template <class T>
class Writer {
 public:
  using Type = T;

  // Creates a DataWriter on `topic_name` with the QoS of data_writer profile `profile`.
  // Throws std::invalid_argument when `topic_name` is a system topic of another type, and
  // std::runtime_error when the profile is unknown or Fast DDS returns null.
  Writer(DdsParticipant& participant, std::string_view topic_name, std::string_view profile)
      : endpoint_(participant, topic_name, IdlType<T>::kTypeName, profile) {}

  // Publishes one sample. False when Fast DDS refuses it: a sample that serializes to more
  // than the IDL's bounds allow (e.g. a sequence longer than ilc::kMaxTrialSamples), or a
  // reliable writer whose history stays full. Never throws.
  // The IDL bound is checked here, whatever the writer's memory policy: a DYNAMIC_REUSABLE
  // pool (trial_record_writer) would otherwise serialize a sequence beyond its bound.
  bool write(const T& sample) noexcept {
    if (T::getCdrSerializedSize(sample) > T::getMaxCdrSerializedSize()) return false;
    return endpoint_.write(&sample);
  }

  // Remote readers currently matched. Never throws.
  std::size_t matched() const noexcept { return endpoint_.matched(); }

  // Reliable writers: waits until every matched reader has acknowledged every sample written
  // (an ASYNCHRONOUS writer may not even have sent the last one yet); true when they have
  // within `timeout`. Call before a process ends after its last write. Never throws.
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout) noexcept {
    return endpoint_.wait_for_acknowledgments(timeout);
  }

  // Readers that were discovered on the topic but refused for incompatible QoS. Never throws.
  std::uint64_t incompatible_qos() const noexcept { return endpoint_.incompatible_qos(); }

  // Waits until at least `n` readers are matched; returns whether they are. Never throws.
  bool wait_for_matched(std::size_t n, std::chrono::milliseconds timeout) const noexcept {
    return endpoint_.wait_for_matched(n, timeout);
  }

  const std::string& topic_name() const noexcept { return endpoint_.topic_name(); }

 private:
  detail::WriterEndpoint endpoint_;
};

}  // namespace flexarm::dds
