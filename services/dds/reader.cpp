#include "dds/reader.hpp"

#include <cstdio>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <stdexcept>

#include "dds/match_count.hpp"

namespace flexarm::dds {

std::string WriterParticipant::text() const {
  std::string out;
  char byte[4];
  for (std::size_t i = 0; i < prefix.size(); ++i) {
    std::snprintf(byte, sizeof byte, i == 0 ? "%02x" : ".%02x", prefix[i]);
    out += byte;
  }
  return out;
}

}  // namespace flexarm::dds

namespace flexarm::dds::detail {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

// Only takes (through the sink) and counts matches: no logging, no computation.
class ReaderListener final : public fdds::DataReaderListener {
 public:
  ReaderListener(SampleSink& sink, MatchCount& count) : sink_(sink), count_(count) {}

  void on_data_available(fdds::DataReader* reader) override { sink_.take_all(*reader); }

  void on_subscription_matched(fdds::DataReader* /*reader*/,
                               const fdds::SubscriptionMatchedStatus& info) override {
    count_.set(info.current_count);
  }

  void on_requested_incompatible_qos(
      fdds::DataReader* /*reader*/,
      const fdds::RequestedIncompatibleQosStatus& /*status*/) override {
    count_.add_incompatible();
  }

 private:
  SampleSink& sink_;
  MatchCount& count_;
};

}  // namespace

struct ReaderEndpoint::Impl {
  std::shared_ptr<void> keep_alive;  // declared first: released last
  fdds::Subscriber* subscriber = nullptr;
  std::string topic_name;
  MatchCount count;
  std::unique_ptr<ReaderListener> listener;
  fdds::DataReader* reader = nullptr;

  ~Impl() {
    if (reader != nullptr) {
      // Detach the listener first so that no new callback starts, then delete; deletion
      // waits for the reader's own threads.
      reader->set_listener(nullptr);
      subscriber->delete_datareader(reader);
    }
  }
};

ReaderEndpoint::ReaderEndpoint(DdsParticipant& participant, std::string_view topic_name,
                               std::string_view type_name, std::string_view profile,
                               SampleSink& sink)
    : impl_(std::make_unique<Impl>()) {
  impl_->keep_alive = participant.keep_alive();
  impl_->subscriber = &participant.subscriber();
  impl_->topic_name = std::string(topic_name);
  impl_->listener = std::make_unique<ReaderListener>(sink, impl_->count);
  fdds::Topic& topic = participant.topic(topic_name, type_name);

  const std::string profile_name(profile);
  fdds::DataReaderQos qos;
  if (impl_->subscriber->get_datareader_qos_from_profile(profile_name, qos) !=
      ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("unknown data_reader profile '" + profile_name + "' for topic '" +
                             impl_->topic_name +
                             "': load deploy/profiles/flexarm.xml (DdsOptions::profile_file or "
                             "FASTRTPS_DEFAULT_PROFILES_FILE)");
  }
  const fdds::StatusMask mask = fdds::StatusMask::data_available()
                                << fdds::StatusMask::subscription_matched()
                                << fdds::StatusMask::requested_incompatible_qos();
  // The profile's QoS, as create_datareader_with_profile would take it; no data-sharing on a
  // participant without shared memory (DdsParticipant::shared_memory()).
  if (!participant.shared_memory()) qos.data_sharing().off();
  impl_->reader = impl_->subscriber->create_datareader(&topic, qos, impl_->listener.get(), mask);
  if (impl_->reader == nullptr) {
    throw std::runtime_error("cannot create a DataReader on topic '" + impl_->topic_name +
                             "' with profile '" + profile_name +
                             "' (inconsistent QoS? see the Fast DDS log)");
  }
}

ReaderEndpoint::~ReaderEndpoint() = default;

std::size_t ReaderEndpoint::matched() const noexcept { return impl_->count.current(); }

std::uint64_t ReaderEndpoint::incompatible_qos() const noexcept {
  return impl_->count.incompatible();
}

bool ReaderEndpoint::wait_for_matched(std::size_t n,
                                      std::chrono::milliseconds timeout) const noexcept {
  return impl_->count.wait_for_at_least(n, timeout);
}

const std::string& ReaderEndpoint::topic_name() const noexcept { return impl_->topic_name; }

}  // namespace flexarm::dds::detail
