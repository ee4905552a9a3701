// DdsParticipant: one DomainParticipant of a service, with every IDL type registered, one
// Publisher and one Subscriber, and the topics its endpoints use.
//
// QoS comes from an XML profiles file (deploy/profiles/flexarm.xml) selected by name; the code
// does not set QoS itself.
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include "dds/idl_types.hpp"

namespace eprosima::fastdds::dds {
class DomainParticipant;
class Publisher;
class Subscriber;
class Topic;
}  // namespace eprosima::fastdds::dds

namespace flexarm::dds {

struct DdsOptions {
  int domain_id = 0;  // overrides the domain id of the participant profile
  // XML profiles file. Empty: only FASTRTPS_DEFAULT_PROFILES_FILE (or
  // ./DEFAULT_FASTRTPS_PROFILES.xml) is loaded, and if `participant_profile` is not defined
  // there the participant gets Fast DDS's built-in defaults.
  std::string profile_file;
  std::string participant_profile = "flexarm_participant";
  std::string name;  // participant name seen by discovery tools; empty: the profile's
};

// RAII owner of a DomainParticipant. Non-copyable, non-movable.
//
// Writers and readers created from it share ownership of the underlying entities, so the
// DomainParticipant is deleted (delete_contained_entities(), then delete_participant()) only
// when the DdsParticipant and every endpoint made from it are gone; destruction order does
// not matter. All member functions are thread-safe.
class DdsParticipant {
 public:
  // Loads the profiles, creates the participant with `options.participant_profile` on
  // `options.domain_id`, registers every IDL type and creates a Publisher and a Subscriber.
  // Throws std::runtime_error when the profiles file cannot be loaded (naming the file), when
  // `participant_profile` is not defined in an explicitly given `profile_file`, when a type
  // cannot be registered, or when Fast DDS returns null for any entity (naming it).
  explicit DdsParticipant(const DdsOptions& options);
  ~DdsParticipant();

  DdsParticipant(const DdsParticipant&) = delete;
  DdsParticipant& operator=(const DdsParticipant&) = delete;
  DdsParticipant(DdsParticipant&&) = delete;
  DdsParticipant& operator=(DdsParticipant&&) = delete;

  // The topic `name` carrying `type_name` (one of IdlType<T>::kTypeName), created on first
  // use. When `name` is one of the system's topics (topics.hpp) the type must be the one the
  // table lists. Throws std::invalid_argument on a type that does not fit the topic, and
  // std::runtime_error if Fast DDS cannot create the topic (for instance because it already
  // exists with another type).
  eprosima::fastdds::dds::Topic& topic(std::string_view name, std::string_view type_name);

  template <class T>
  eprosima::fastdds::dds::Topic& topic(std::string_view name) {
    return topic(name, IdlType<T>::kTypeName);
  }

  eprosima::fastdds::dds::DomainParticipant& native() const noexcept;
  eprosima::fastdds::dds::Publisher& publisher() const noexcept;
  eprosima::fastdds::dds::Subscriber& subscriber() const noexcept;

  // Held by every endpoint; keeps the entities above alive. Never null.
  std::shared_ptr<void> keep_alive() const noexcept;

  int domain_id() const noexcept;

 private:
  struct Entities;
  std::shared_ptr<Entities> entities_;
};

}  // namespace flexarm::dds
