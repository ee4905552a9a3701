#include "bridge/bridge_node.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <string>
#include <utility>

#include "dds/cdr_payload.hpp"
#include "dds/participant.hpp"
#include "dds/reader.hpp"
#include "dds/topics.hpp"
#include "flexarm_idl/idl_source.hpp"

namespace flexarm::bridge {
namespace {

// The reader profile of the bridge on a topic: the recorder's on the loop topics (best
// effort, keep last 4096, no data-sharing: a whole trial waits for the loop below), else the
// topic's ordinary one.
std::string_view readerProfileOf(const dds::TopicSpec& t) {
  return t.reader_profile == dds::profile::kLoopReader ? dds::profile::kRecorderReader
                                                       : t.reader_profile;
}

// One topic: its reader, the PubSubType that serializes its samples, its channel id.
class Tap {
 public:
  virtual ~Tap() = default;
  // Every queued sample, serialized, to `server`; returns how many. Throws std::bad_alloc.
  virtual std::size_t drainTo(BridgeServer& server) = 0;
  virtual std::uint64_t unserializable() const noexcept = 0;
};

template <class T>
class TypedTap final : public Tap {
 public:
  TypedTap(dds::DdsParticipant& participant, const dds::TopicSpec& spec, std::uint32_t channel,
           std::shared_ptr<dds::Notifier> notifier)
      : reader_(participant, spec.name, readerProfileOf(spec), dds::ReaderMode::Queue,
                std::move(notifier)),
        type_(dds::make_pub_sub_type(spec.type_name)),
        channel_(channel) {}

  std::size_t drainTo(BridgeServer& server) override {
    std::vector<dds::FromWriter<T>> samples = reader_.drain_with_writers();
    for (dds::FromWriter<T>& f : samples) {
      if (!dds::serialize_sample(*type_, &f.sample, payload_)) {
        ++unserializable_;
        continue;
      }
      OutgoingSample out;
      out.channel_id = channel_;
      out.receive_time_ns = f.reception_ns;
      out.cdr.assign(reinterpret_cast<const char*>(payload_.data), payload_.length);
      server.offer(std::move(out));
    }
    return samples.size();
  }

  std::uint64_t unserializable() const noexcept override { return unserializable_; }

 private:
  dds::Reader<T> reader_;
  std::unique_ptr<eprosima::fastdds::dds::TopicDataType> type_;
  eprosima::fastrtps::rtps::SerializedPayload_t payload_;
  std::uint32_t channel_;
  std::uint64_t unserializable_ = 0;
};

std::unique_ptr<Tap> makeTap(dds::DdsParticipant& p, const dds::TopicSpec& spec,
                             std::uint32_t channel, std::shared_ptr<dds::Notifier> n) {
#define FLEXARM_BRIDGE_TAP(Type)                            \
  if (spec.type_name == dds::IdlType<ilc::Type>::kTypeName) \
    return std::make_unique<TypedTap<ilc::Type>>(p, spec, channel, n);
  FLEXARM_BRIDGE_TAP(SensorSample)
  FLEXARM_BRIDGE_TAP(ActuatorCommand)
  FLEXARM_BRIDGE_TAP(ArmAngleEstimate)
  FLEXARM_BRIDGE_TAP(IlcInput)
  FLEXARM_BRIDGE_TAP(PlantTrial)
  FLEXARM_BRIDGE_TAP(EstimateTrial)
  FLEXARM_BRIDGE_TAP(CommandTrial)
  FLEXARM_BRIDGE_TAP(TrialControl)
  FLEXARM_BRIDGE_TAP(TrialState)
  FLEXARM_BRIDGE_TAP(ServiceStatus)
  FLEXARM_BRIDGE_TAP(PlantDiagnostics)
#undef FLEXARM_BRIDGE_TAP
  throw std::logic_error("bridge: no reader for the topic type " + std::string(spec.type_name));
}

dds::DdsOptions bridgeDdsOptions(const node::ServiceOptions& options) {
  dds::DdsOptions o = options.ddsOptions();
  o.name = "flexarm-bridge";
  o.security_identity = "monitor";  // subscribe-only, every topic (tools/security)
  return o;
}

}  // namespace

std::vector<Channel> topicChannels() {
  std::vector<Channel> channels;
  const std::string idl(ilc::idlSource());
  std::uint32_t id = 1;
  for (const dds::TopicSpec& t : dds::all_topics()) {
    channels.push_back(
        Channel{id++, std::string(t.name), "cdr", std::string(t.type_name), idl, "omgidl"});
  }
  return channels;
}

struct BridgeNode::Impl {
  dds::DdsParticipant participant;
  std::shared_ptr<dds::Notifier> notifier = std::make_shared<dds::Notifier>();
  std::unique_ptr<BridgeServer> server;  // before the taps: destroyed after them
  std::vector<std::unique_ptr<Tap>> taps;

  Impl(const node::ServiceOptions& options, BridgeServerOptions server_options)
      : participant(bridgeDdsOptions(options)) {
    const std::vector<Channel> channels = topicChannels();
    server = std::make_unique<BridgeServer>(std::move(server_options), channels);
    for (std::size_t i = 0; i < dds::all_topics().size(); ++i)
      taps.push_back(makeTap(participant, dds::all_topics()[i], channels[i].id, notifier));
  }
};

BridgeNode::BridgeNode(const node::ServiceOptions& options, BridgeServerOptions server)
    : impl_(std::make_unique<Impl>(options, std::move(server))) {}

BridgeNode::~BridgeNode() {
  // The readers first (no more samples), then the server.
  impl_->taps.clear();
  impl_->server.reset();
}

std::uint16_t BridgeNode::port() const noexcept { return impl_->server->port(); }

int BridgeNode::run() noexcept {
  using Clock = std::chrono::steady_clock;
  std::uint64_t forwarded = 0;
  auto last_log = Clock::now();
  std::uint64_t forwarded_at_log = 0;
  while (!node::stopRequested()) {
    const std::uint64_t seen = impl_->notifier->generation();
    std::size_t n = 0;
    try {
      for (const auto& tap : impl_->taps) n += tap->drainTo(*impl_->server);
    } catch (const std::exception& e) {
      spdlog::error("bridge: taking samples failed: {}", e.what());
    }
    forwarded += n;
    const auto now = Clock::now();
    if (now - last_log >= std::chrono::seconds(10) && forwarded != forwarded_at_log) {
      const double s = std::chrono::duration<double>(now - last_log).count();
      const BridgeCounters c = impl_->server->counters();
      spdlog::info(
          "bridge: {:.0f} samples/s from DDS; {} clients so far, {} messages sent, {} "
          "dropped for slow clients",
          static_cast<double>(forwarded - forwarded_at_log) / s, c.clients, c.sent,
          c.client_dropped);
      last_log = now;
      forwarded_at_log = forwarded;
    }
    if (n == 0)
      (void)impl_->notifier->wait_until_change(seen, Clock::now() + std::chrono::milliseconds(100));
  }
  std::uint64_t unserializable = 0;
  for (const auto& tap : impl_->taps) unserializable += tap->unserializable();
  if (unserializable > 0)
    spdlog::warn("bridge: {} samples could not be serialized (skipped)", unserializable);
  return 0;
}

}  // namespace flexarm::bridge
