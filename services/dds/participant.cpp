#include "dds/participant.hpp"

#include <spdlog/spdlog.h>

#include <arpa/inet.h>
#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/SubscriberQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/statistics/dds/domain/DomainParticipant.hpp>
#include <fastdds/statistics/topic_names.hpp>

#include <algorithm>
#include <cstdlib>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>

#include "dds/duration.hpp"
#include "dds/participant_id.hpp"
#include "dds/thread_id_cache.hpp"
#include "dds/topics.hpp"

namespace flexarm::dds {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

template <class T>
std::string streamed(const T& value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

// Logs every discovery event at debug level: which remote participants, readers and writers
// this participant saw come and go. Installed when the caller gives no listener and the log
// level is debug or lower; a service started with --log-level debug thus shows in its log
// whom it matched.
class DiscoveryLog final : public fdds::DomainParticipantListener {
 public:
  void on_participant_discovery(
      fdds::DomainParticipant*,
      eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
    const char* what = info.status == Status::DISCOVERED_PARTICIPANT    ? "discovered"
                       : info.status == Status::CHANGED_QOS_PARTICIPANT ? "changed"
                       : info.status == Status::REMOVED_PARTICIPANT     ? "removed"
                                                                        : "dropped (lease)";
    if (info.status == Status::DISCOVERED_PARTICIPANT) {
      spdlog::debug("dds: participant {} '{}' {} (metatraffic {}, data {})",
                    streamed(info.info.m_guid.guidPrefix), info.info.m_participantName.to_string(),
                    what, streamed(info.info.metatraffic_locators),
                    streamed(info.info.default_locators));
      return;
    }
    spdlog::debug("dds: participant {} '{}' {}", streamed(info.info.m_guid.guidPrefix),
                  info.info.m_participantName.to_string(), what);
  }
  void on_subscriber_discovery(fdds::DomainParticipant*,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::ReaderDiscoveryInfo;
    if (info.status != Status::CHANGED_QOS_READER)
      endpoint("reader", info.info, info.status == Status::DISCOVERED_READER);
  }
  void on_publisher_discovery(fdds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::WriterDiscoveryInfo;
    if (info.status != Status::CHANGED_QOS_WRITER)
      endpoint("writer", info.info, info.status == Status::DISCOVERED_WRITER);
  }

 private:
  template <class ProxyData>
  static void endpoint(const char* kind, const ProxyData& proxy, bool discovered) {
    spdlog::debug("dds: {} {} on '{}' {}", kind, streamed(proxy.guid()),
                  proxy.topicName().to_string(), discovered ? "discovered" : "removed");
  }
};

}  // namespace

// The DomainParticipant, its topics and its participant id: one per DdsParticipant, or one per
// process for every DdsParticipant of DdsOptions::share with the same settings.
struct DdsParticipant::Domain {
  // Fast DDS 2.9's delete_contained_entities() deletes the statistics DataWriters while the
  // receive and send threads may still write to them (a deadlock at shutdown, seen with
  // NETWORK_LATENCY_TOPIC). disable_statistics_datawriter() first detaches each writer from
  // the statistics listener, then deletes it; done for every statistics topic before the
  // rest (a topic that is not enabled is no error).
  void disable_statistics_writers() noexcept {
#ifdef FASTDDS_STATISTICS
    namespace stats = eprosima::fastdds::statistics;
    auto* p = stats::dds::DomainParticipant::narrow(participant);
    if (p == nullptr) {
      return;
    }
    for (const char* topic :
         {stats::HISTORY_LATENCY_TOPIC, stats::NETWORK_LATENCY_TOPIC,
          stats::PUBLICATION_THROUGHPUT_TOPIC, stats::SUBSCRIPTION_THROUGHPUT_TOPIC,
          stats::RTPS_SENT_TOPIC, stats::RTPS_LOST_TOPIC, stats::RESENT_DATAS_TOPIC,
          stats::HEARTBEAT_COUNT_TOPIC, stats::ACKNACK_COUNT_TOPIC, stats::NACKFRAG_COUNT_TOPIC,
          stats::GAP_COUNT_TOPIC, stats::DATA_COUNT_TOPIC, stats::PDP_PACKETS_TOPIC,
          stats::EDP_PACKETS_TOPIC, stats::DISCOVERY_TOPIC, stats::SAMPLE_DATAS_TOPIC,
          stats::PHYSICAL_DATA_TOPIC}) {
      if (p->disable_statistics_datawriter(topic) != ReturnCode_t::RETCODE_OK) {
        spdlog::warn("dds: cannot disable the statistics writer of {}", topic);
      }
    }
#endif
  }

  fdds::DomainParticipant* participant = nullptr;
  DdsOptions options;  // as created (the participant id it got)
  bool shared_memory = false;  // its QoS has a shared-memory transport (or the builtin ones)
  std::mutex topics_mutex;
  std::map<std::string, fdds::Topic*, std::less<>> topics;
  // The participant id this process holds (DdsOptions::participant_id < 0); released after
  // the participant is deleted (members are destroyed after the destructor's body).
  std::optional<ParticipantIdLease> id_lease;
  // The listener when the caller gives none and debug logging is on.
  std::unique_ptr<DiscoveryLog> discovery_log;

  Domain() = default;
  Domain(const Domain&) = delete;
  Domain& operator=(const Domain&) = delete;

  ~Domain() {
    if (participant == nullptr) {
      return;
    }
    disable_statistics_writers();
    if (participant->delete_contained_entities() != ReturnCode_t::RETCODE_OK) {
      spdlog::error("dds: delete_contained_entities failed on domain {}",
                    participant->get_domain_id());
    }
    if (fdds::DomainParticipantFactory::get_instance()->delete_participant(participant) !=
        ReturnCode_t::RETCODE_OK) {
      spdlog::error("dds: delete_participant failed");
    }
  }
};

// What one DdsParticipant owns: its Publisher and Subscriber (its partitions), on its Domain.
struct DdsParticipant::Entities {
  std::shared_ptr<Domain> domain;  // declared first: released last
  fdds::Publisher* publisher = nullptr;
  fdds::Subscriber* subscriber = nullptr;

  Entities() = default;
  Entities(const Entities&) = delete;
  Entities& operator=(const Entities&) = delete;

  // Every endpoint made from this object is gone (each holds keep_alive()): the Publisher and
  // the Subscriber are empty. A Domain of this object alone deletes them with the rest.
  ~Entities() {
    if (!domain || domain->participant == nullptr) return;
    if (publisher != nullptr && domain->participant->delete_publisher(publisher) !=
                                    ReturnCode_t::RETCODE_OK)
      spdlog::error("dds: delete_publisher failed");
    if (subscriber != nullptr && domain->participant->delete_subscriber(subscriber) !=
                                     ReturnCode_t::RETCODE_OK)
      spdlog::error("dds: delete_subscriber failed");
  }
};

namespace {

void load_profiles(const DdsOptions& options) {
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  // FASTRTPS_DEFAULT_PROFILES_FILE and ./DEFAULT_FASTRTPS_PROFILES.xml; a missing file is not
  // an error here.
  factory->load_profiles();
  if (!options.profile_file.empty() &&
      factory->load_XML_profiles_file(options.profile_file) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("cannot load the Fast DDS XML profiles file '" + options.profile_file +
                             "'");
  }
}

// The host, user and process of the participant, announced in its discovery data so that
// monitors can tell the hosts apart. Fast DDS fills these properties in when they are present
// and empty; a profile's propertiesPolicy replaces its defaults, so they are added back here.
void announce_physical_data(fdds::DomainParticipantQos& qos) {
  auto& properties = qos.properties().properties();
  for (const char* name :
       {fdds::parameter_policy_physical_data_host, fdds::parameter_policy_physical_data_user,
        fdds::parameter_policy_physical_data_process}) {
    auto it = std::find_if(properties.begin(), properties.end(),
                           [name](const auto& p) { return p.name() == name; });
    if (it == properties.end()) {
      properties.emplace_back(name, "", true);
    } else {
      it->propagate(true);
    }
  }
}

// Every UDPv4 transport of the profile gets `interface_whitelist`. The descriptors are copied
// first: the profile's own ones are shared with every later participant of the process.
void apply_interface_whitelist(const DdsOptions& options, fdds::DomainParticipantQos& qos) {
  if (options.interface_whitelist.empty()) {
    return;
  }
  int changed = 0;
  for (auto& descriptor : qos.transport().user_transports) {
    auto udp =
        std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(descriptor);
    if (!udp) {
      continue;
    }
    auto copy = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(*udp);
    copy->interfaceWhiteList = options.interface_whitelist;
    descriptor = copy;
    ++changed;
  }
  if (changed == 0) {
    spdlog::warn(
        "dds: participant profile '{}' has no UDPv4 transport; the interface whitelist "
        "is not applied",
        options.participant_profile);
  }
}

void drop_shared_memory(const DdsOptions& options, fdds::DomainParticipantQos& qos) {
  if (options.shared_memory) return;
  auto& transports = qos.transport().user_transports;
  transports.erase(
      std::remove_if(
          transports.begin(), transports.end(),
          [](const auto& d) {
            return std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(
                       d) != nullptr;
          }),
      transports.end());
  if (qos.transport().use_builtin_transports) {  // Fast DDS's builtin SHM + UDPv4: UDPv4 only
    qos.transport().use_builtin_transports = false;
    transports.push_back(std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>());
  }
  if (transports.empty()) {
    throw std::invalid_argument("participant profile '" + options.participant_profile +
                                "' has no transport besides shared memory: UDP only leaves "
                                "it none");
  }
}

// Shared memory among the transports: a SHM descriptor, or Fast DDS's builtin ones (SHM and
// UDPv4).
bool has_shared_memory(const fdds::DomainParticipantQos& qos) {
  if (qos.transport().use_builtin_transports) return true;
  for (const auto& d : qos.transport().user_transports)
    if (std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(d))
      return true;
  return false;
}

// Every shared-memory transport of the profile gets a segment of at least
// options.shm_segment_size (copied first, as in apply_interface_whitelist).
void apply_shm_segment_size(const DdsOptions& options, fdds::DomainParticipantQos& qos) {
  if (options.shm_segment_size == 0) return;
  for (auto& descriptor : qos.transport().user_transports) {
    auto shm = std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(
        descriptor);
    if (!shm || shm->segment_size() >= options.shm_segment_size) continue;
    auto copy = std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(*shm);
    copy->segment_size(options.shm_segment_size);
    descriptor = copy;
  }
}

void apply_discovery_servers(const DdsOptions& options, fdds::DomainParticipantQos& qos) {
  if (options.discovery_servers.empty()) {
    return;
  }
  namespace rtps = eprosima::fastrtps::rtps;
  auto& discovery = qos.wire_protocol().builtin.discovery_config;
  if (discovery.discoveryProtocol != rtps::DiscoveryProtocol_t::CLIENT &&
      discovery.discoveryProtocol != rtps::DiscoveryProtocol_t::SUPER_CLIENT) {
    spdlog::warn(
        "dds: participant profile '{}' is not a discovery-server client; the discovery "
        "servers '{}' are not used",
        options.participant_profile, options.discovery_servers);
    return;
  }
  rtps::RemoteServerList_t servers;
  if (!eprosima::fastdds::rtps::load_environment_server_info(options.discovery_servers, servers) ||
      servers.empty()) {
    throw std::runtime_error("discovery servers '" + options.discovery_servers +
                             "': not a list of host:port (host an IPv4 address or a name that "
                             "resolves), separated by ';'");
  }
  discovery.m_DiscoveryServers = servers;
}

// The builtin security plugins' properties (Fast DDS 2.9: dds.sec.*), after the profile's own.
void apply_security(const DdsOptions& options, fdds::DomainParticipantQos& qos) {
  if (options.security_dir.empty()) {
    return;
  }
  const SecurityFiles files = security_files(options.security_dir, options.security_identity);
  check_security_files(files);
  auto& properties = qos.properties().properties();
  const auto file = [](const std::string& path) { return "file://" + path; };
  const std::pair<const char*, std::string> entries[] = {
      {"dds.sec.auth.plugin", "builtin.PKI-DH"},
      {"dds.sec.auth.builtin.PKI-DH.identity_ca", file(files.ca)},
      {"dds.sec.auth.builtin.PKI-DH.identity_certificate", file(files.certificate)},
      {"dds.sec.auth.builtin.PKI-DH.private_key", file(files.private_key)},
      {"dds.sec.access.plugin", "builtin.Access-Permissions"},
      {"dds.sec.access.builtin.Access-Permissions.permissions_ca", file(files.ca)},
      {"dds.sec.access.builtin.Access-Permissions.governance", file(files.governance)},
      {"dds.sec.access.builtin.Access-Permissions.permissions", file(files.permissions)},
      {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"},
  };
  for (const auto& [name, value] : entries) {
    properties.emplace_back(name, value);
  }
}

fdds::DomainParticipantQos participant_qos(const DdsOptions& options) {
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos qos = factory->get_default_participant_qos();
  if (factory->get_participant_qos_from_profile(options.participant_profile, qos) !=
      ReturnCode_t::RETCODE_OK) {
    if (!options.profile_file.empty()) {
      throw std::runtime_error("participant profile '" + options.participant_profile +
                               "' is not defined in '" + options.profile_file + "'");
    }
    spdlog::warn(
        "dds: participant profile '{}' not found (no profiles file given and none in "
        "FASTRTPS_DEFAULT_PROFILES_FILE); using Fast DDS defaults",
        options.participant_profile);
    qos = factory->get_default_participant_qos();
  }
  if (!options.name.empty()) {
    qos.name(options.name);
  }
  if (options.participant_id >= 0) qos.wire_protocol().participant_id = options.participant_id;
  apply_interface_whitelist(options, qos);
  drop_shared_memory(options, qos);
  apply_shm_segment_size(options, qos);
  apply_discovery_servers(options, qos);
  announce_physical_data(qos);
  apply_security(options, qos);
  return qos;
}

}  // namespace

void apply_deployment_environment(DdsOptions& options) {
  if (const char* v = std::getenv("FLEXARM_INTERFACE"); v != nullptr && *v != '\0') {
    std::vector<std::string> addresses;
    const std::string text(v);
    std::size_t begin = 0;
    while (begin <= text.size()) {
      const std::size_t end = std::min(text.find(',', begin), text.size());
      const std::string address = text.substr(begin, end - begin);
      in_addr parsed{};
      if (address.empty() || inet_pton(AF_INET, address.c_str(), &parsed) != 1) {
        throw std::invalid_argument("FLEXARM_INTERFACE = '" + text + "': '" + address +
                                    "' is not an IPv4 address (expected e.g. 10.0.0.5 or "
                                    "10.0.0.5,127.0.0.1)");
      }
      addresses.push_back(address);
      begin = end + 1;
    }
    options.interface_whitelist = addresses;
  }
  if (const char* v = std::getenv("FLEXARM_DISCOVERY_SERVER"); v != nullptr && *v != '\0') {
    options.discovery_servers = v;
  }
}

namespace {

// The key of a shared Domain: every setting that shapes the DomainParticipant.
std::string share_key(const DdsOptions& o) {
  std::string key = std::to_string(o.domain_id) + '\n' + o.profile_file + '\n' +
                    o.participant_profile + '\n' + std::to_string(o.participant_id) + '\n' +
                    o.discovery_servers + '\n' + o.security_dir + '\n' + o.security_identity +
                    '\n' + (o.shared_memory ? "shm" : "udp") + '\n' +
                    std::to_string(o.shm_segment_size);
  for (const std::string& a : o.interface_whitelist) key += '\n' + a;
  return key;
}

std::mutex g_shared_mutex;
std::map<std::string, std::weak_ptr<void>> g_shared;  // share_key -> Domain

}  // namespace

std::shared_ptr<DdsParticipant::Domain> DdsParticipant::make_domain(const DdsOptions& given) {
  // Links thread_id_cache.cpp's syscall() into the program (the thread id Fast DDS asks for).
  if (!thread_id_cache_installed())
    spdlog::debug("dds: syscall() is not thread_id_cache.cpp's: SYS_gettid is a system call");
  auto domain = std::make_shared<Domain>();
  DdsOptions options = given;
  if (options.participant_id < 0) {
    domain->id_lease = ParticipantIdLease::acquire(options.domain_id);
    if (domain->id_lease) {
      options.participant_id = domain->id_lease->id();
    } else {
      spdlog::warn(
          "dds: every participant id 0 .. 119 of domain {} is held or has a stale "
          "shared-memory port (fastdds shm clean removes those); Fast DDS chooses",
          options.domain_id);
    }
  }
  load_profiles(options);
  const fdds::DomainParticipantQos qos = participant_qos(options);
  domain->shared_memory = has_shared_memory(qos);
  // Before any participant exists: Fast DDS's TypeObjectFactory is not thread-safe, and a
  // participant's discovery threads read it as soon as a remote endpoint is discovered.
  register_idl_type_objects();

  auto* factory = fdds::DomainParticipantFactory::get_instance();
  if (options.listener == nullptr && spdlog::should_log(spdlog::level::debug)) {
    domain->discovery_log = std::make_unique<DiscoveryLog>();
    options.listener = domain->discovery_log.get();
  }
  // Discovery callbacks reach the listener whatever the mask; no status callback is taken away
  // from the endpoints' own listeners.
  domain->participant =
      factory->create_participant(static_cast<fdds::DomainId_t>(options.domain_id), qos,
                                  options.listener, fdds::StatusMask::none());
  if (domain->participant == nullptr && domain->id_lease) {
    // Fast DDS may hold the id for a participant of this process created outside a lease
    // (or one whose creation failed): not this id again, and once more with Fast DDS's own
    // choice. A participant refused for another reason (DDS Security) fails again below.
    domain->id_lease->give_up();
    domain->id_lease.reset();
    options.participant_id = -1;
    const fdds::DomainParticipantQos retry = participant_qos(options);
    domain->participant =
        factory->create_participant(static_cast<fdds::DomainId_t>(options.domain_id), retry,
                                    options.listener, fdds::StatusMask::none());
  }
  if (domain->participant == nullptr && !options.security_dir.empty()) {
    const SecurityFiles f = security_files(options.security_dir, options.security_identity);
    throw std::runtime_error(
        "cannot create a secured DomainParticipant on domain " + std::to_string(options.domain_id) +
        " as '" + options.security_identity + "': DDS Security refused its set-up (certificate '" +
        f.certificate + "', permissions '" + f.permissions + "', governance '" + f.governance +
        "', CA '" + f.ca + "'; the Fast DDS log above says which check failed)");
  }
  if (domain->participant == nullptr) {
    throw std::runtime_error("cannot create a DomainParticipant on domain " +
                             std::to_string(options.domain_id) + " with profile '" +
                             options.participant_profile + "'");
  }
  register_idl_types(*domain->participant);

  domain->options = options;
  return domain;
}

DdsParticipant::DdsParticipant(const DdsOptions& given) : entities_(std::make_shared<Entities>()) {
  if (given.share) {
    std::lock_guard<std::mutex> lock(g_shared_mutex);  // one Domain per key, however many threads
    std::weak_ptr<void>& slot = g_shared[share_key(given)];
    entities_->domain = std::static_pointer_cast<Domain>(slot.lock());
    if (!entities_->domain) {
      entities_->domain = make_domain(given);
      slot = entities_->domain;
    }
  } else {
    entities_->domain = make_domain(given);
  }
  const DdsOptions& options = entities_->domain->options;
  fdds::DomainParticipant* participant = entities_->domain->participant;
  fdds::PublisherQos publisher_qos = fdds::PUBLISHER_QOS_DEFAULT;
  fdds::SubscriberQos subscriber_qos = fdds::SUBSCRIBER_QOS_DEFAULT;
  for (const std::string& p : given.partitions) {
    publisher_qos.partition().push_back(p.c_str());
    subscriber_qos.partition().push_back(p.c_str());
  }
  entities_->publisher = participant->create_publisher(publisher_qos);
  if (entities_->publisher == nullptr) {
    throw std::runtime_error("cannot create a Publisher on domain " +
                             std::to_string(options.domain_id));
  }
  entities_->subscriber = participant->create_subscriber(subscriber_qos);
  if (entities_->subscriber == nullptr) {
    throw std::runtime_error("cannot create a Subscriber on domain " +
                             std::to_string(options.domain_id));
  }
  spdlog::debug("dds: participant '{}' on domain {}, profile '{}', participant id {}{}",
                participant->get_qos().name().to_string(), options.domain_id,
                options.participant_profile,
                entities_->domain->id_lease ? std::to_string(options.participant_id) + " (leased)"
                : options.participant_id < 0 ? std::string("chosen by Fast DDS")
                                             : std::to_string(options.participant_id),
                entities_->domain.use_count() > 1 ? ", shared in this process" : "");
}

DdsParticipant::~DdsParticipant() = default;

fdds::Topic& DdsParticipant::topic(std::string_view name, std::string_view type_name) {
  if (const TopicSpec* spec = find_topic_spec(name);
      spec != nullptr && spec->type_name != type_name) {
    throw std::invalid_argument("topic '" + std::string(name) + "' carries " +
                                std::string(spec->type_name) + ", not " + std::string(type_name));
  }
  Domain& domain = *entities_->domain;
  std::lock_guard<std::mutex> lock(domain.topics_mutex);
  if (auto it = domain.topics.find(name); it != domain.topics.end()) {
    if (it->second->get_type_name() != type_name) {
      throw std::invalid_argument("topic '" + std::string(name) + "' already exists with type " +
                                  it->second->get_type_name() + ", not " + std::string(type_name));
    }
    return *it->second;
  }
  fdds::Topic* topic = domain.participant->create_topic(
      std::string(name), std::string(type_name), fdds::TOPIC_QOS_DEFAULT);
  if (topic == nullptr) {
    throw std::runtime_error("cannot create topic '" + std::string(name) + "' of type " +
                             std::string(type_name));
  }
  domain.topics.emplace(std::string(name), topic);
  return *topic;
}

fdds::DomainParticipant& DdsParticipant::native() const noexcept {
  return *entities_->domain->participant;
}

fdds::Publisher& DdsParticipant::publisher() const noexcept { return *entities_->publisher; }

fdds::Subscriber& DdsParticipant::subscriber() const noexcept { return *entities_->subscriber; }

std::shared_ptr<void> DdsParticipant::keep_alive() const noexcept { return entities_; }

bool DdsParticipant::shared_memory() const noexcept { return entities_->domain->shared_memory; }

int DdsParticipant::domain_id() const noexcept {
  return static_cast<int>(entities_->domain->participant->get_domain_id());
}

bool DdsParticipant::wait_for_acknowledgments(std::chrono::milliseconds timeout) const noexcept {
  return entities_->publisher->wait_for_acknowledgments(detail::to_duration(timeout)) ==
         ReturnCode_t::RETCODE_OK;
}

}  // namespace flexarm::dds
