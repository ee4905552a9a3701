#include "dds/writer.hpp"

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <stdexcept>

#include "dds/duration.hpp"
#include "dds/match_count.hpp"

namespace flexarm::dds::detail {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

class WriterListener final : public fdds::DataWriterListener {
 public:
  explicit WriterListener(MatchCount& count) : count_(count) {}

  void on_publication_matched(fdds::DataWriter* /*writer*/,
                              const fdds::PublicationMatchedStatus& info) override {
    count_.set(info.current_count);
  }

  void on_offered_incompatible_qos(fdds::DataWriter* /*writer*/,
                                   const fdds::OfferedIncompatibleQosStatus& /*status*/) override {
    count_.add_incompatible();
  }

 private:
  MatchCount& count_;
};

}  // namespace

struct WriterEndpoint::Impl {
  std::shared_ptr<void> keep_alive;  // declared first: released last
  fdds::Publisher* publisher = nullptr;
  std::string topic_name;
  MatchCount count;
  WriterListener listener{count};
  fdds::DataWriter* writer = nullptr;

  ~Impl() {
    if (writer != nullptr) {
      publisher->delete_datawriter(writer);
    }
  }
};

WriterEndpoint::WriterEndpoint(DdsParticipant& participant, std::string_view topic_name,
                               std::string_view type_name, std::string_view profile)
    : impl_(std::make_unique<Impl>()) {
  impl_->keep_alive = participant.keep_alive();
  impl_->publisher = &participant.publisher();
  impl_->topic_name = std::string(topic_name);
  fdds::Topic& topic = participant.topic(topic_name, type_name);

  const std::string profile_name(profile);
  fdds::DataWriterQos qos;
  if (impl_->publisher->get_datawriter_qos_from_profile(profile_name, qos) !=
      ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("unknown data_writer profile '" + profile_name + "' for topic '" +
                             impl_->topic_name +
                             "': load deploy/profiles/flexarm.xml (DdsOptions::profile_file or "
                             "FASTRTPS_DEFAULT_PROFILES_FILE)");
  }
  const fdds::StatusMask mask = fdds::StatusMask::publication_matched()
                                << fdds::StatusMask::offered_incompatible_qos();
  // The profile's QoS, as create_datawriter_with_profile would take it; no data-sharing on a
  // participant without shared memory (DdsParticipant::shared_memory()).
  if (!participant.shared_memory()) qos.data_sharing().off();
  impl_->writer = impl_->publisher->create_datawriter(&topic, qos, &impl_->listener, mask);
  if (impl_->writer == nullptr) {
    throw std::runtime_error("cannot create a DataWriter on topic '" + impl_->topic_name +
                             "' with profile '" + profile_name +
                             "' (inconsistent QoS? see the Fast DDS log)");
  }
}

WriterEndpoint::~WriterEndpoint() = default;
WriterEndpoint::WriterEndpoint(WriterEndpoint&&) noexcept = default;
WriterEndpoint& WriterEndpoint::operator=(WriterEndpoint&&) noexcept = default;

bool WriterEndpoint::write(const void* sample) noexcept {
  // DataWriter::write takes a non-const pointer but only serializes the sample.
  return impl_->writer->write(const_cast<void*>(sample));
}

std::size_t WriterEndpoint::matched() const noexcept { return impl_->count.current(); }

bool WriterEndpoint::wait_for_acknowledgments(std::chrono::milliseconds timeout) noexcept {
  if (impl_->writer == nullptr) return false;
  return impl_->writer->wait_for_acknowledgments(to_duration(timeout)) == ReturnCode_t::RETCODE_OK;
}

std::uint64_t WriterEndpoint::incompatible_qos() const noexcept {
  return impl_->count.incompatible();
}

bool WriterEndpoint::wait_for_matched(std::size_t n,
                                      std::chrono::milliseconds timeout) const noexcept {
  return impl_->count.wait_for_at_least(n, timeout);
}

const std::string& WriterEndpoint::topic_name() const noexcept { return impl_->topic_name; }

}  // namespace flexarm::dds::detail
