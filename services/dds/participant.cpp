#include "dds/participant.hpp"

#include <spdlog/spdlog.h>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>

#include "dds/topics.hpp"

namespace flexarm::dds {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

struct DdsParticipant::Entities {
  fdds::DomainParticipant* participant = nullptr;
  fdds::Publisher* publisher = nullptr;
  fdds::Subscriber* subscriber = nullptr;
  std::mutex topics_mutex;
  std::map<std::string, fdds::Topic*, std::less<>> topics;

  Entities() = default;
  Entities(const Entities&) = delete;
  Entities& operator=(const Entities&) = delete;

  ~Entities() {
    if (participant == nullptr) {
      return;
    }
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
  return qos;
}

}  // namespace

DdsParticipant::DdsParticipant(const DdsOptions& options)
    : entities_(std::make_shared<Entities>()) {
  load_profiles(options);
  const fdds::DomainParticipantQos qos = participant_qos(options);
  // Before any participant exists: Fast DDS's TypeObjectFactory is not thread-safe, and a
  // participant's discovery threads read it as soon as a remote endpoint is discovered.
  register_idl_type_objects();

  auto* factory = fdds::DomainParticipantFactory::get_instance();
  entities_->participant = factory->create_participant(
      static_cast<fdds::DomainId_t>(options.domain_id), qos, nullptr, fdds::StatusMask::none());
  if (entities_->participant == nullptr) {
    throw std::runtime_error("cannot create a DomainParticipant on domain " +
                             std::to_string(options.domain_id) + " with profile '" +
                             options.participant_profile + "'");
  }
  register_idl_types(*entities_->participant);

  entities_->publisher = entities_->participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  if (entities_->publisher == nullptr) {
    throw std::runtime_error("cannot create a Publisher on domain " +
                             std::to_string(options.domain_id));
  }
  entities_->subscriber = entities_->participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (entities_->subscriber == nullptr) {
    throw std::runtime_error("cannot create a Subscriber on domain " +
                             std::to_string(options.domain_id));
  }
  spdlog::debug("dds: participant '{}' on domain {} (profile '{}')", qos.name().to_string(),
                options.domain_id, options.participant_profile);
}

DdsParticipant::~DdsParticipant() = default;

fdds::Topic& DdsParticipant::topic(std::string_view name, std::string_view type_name) {
  if (const TopicSpec* spec = find_topic_spec(name);
      spec != nullptr && spec->type_name != type_name) {
    throw std::invalid_argument("topic '" + std::string(name) + "' carries " +
                                std::string(spec->type_name) + ", not " + std::string(type_name));
  }
  std::lock_guard<std::mutex> lock(entities_->topics_mutex);
  if (auto it = entities_->topics.find(name); it != entities_->topics.end()) {
    if (it->second->get_type_name() != type_name) {
      throw std::invalid_argument("topic '" + std::string(name) + "' already exists with type " +
                                  it->second->get_type_name() + ", not " + std::string(type_name));
    }
    return *it->second;
  }
  fdds::Topic* topic = entities_->participant->create_topic(
      std::string(name), std::string(type_name), fdds::TOPIC_QOS_DEFAULT);
  if (topic == nullptr) {
    throw std::runtime_error("cannot create topic '" + std::string(name) + "' of type " +
                             std::string(type_name));
  }
  entities_->topics.emplace(std::string(name), topic);
  return *topic;
}

fdds::DomainParticipant& DdsParticipant::native() const noexcept { return *entities_->participant; }

fdds::Publisher& DdsParticipant::publisher() const noexcept { return *entities_->publisher; }

fdds::Subscriber& DdsParticipant::subscriber() const noexcept { return *entities_->subscriber; }

std::shared_ptr<void> DdsParticipant::keep_alive() const noexcept { return entities_; }

int DdsParticipant::domain_id() const noexcept {
  return static_cast<int>(entities_->participant->get_domain_id());
}

}  // namespace flexarm::dds
