// DdsParticipant: one DomainParticipant of a service, with every IDL type registered, one
// Publisher and one Subscriber, and the topics its endpoints use.
//
// QoS comes from an XML profiles file (deploy/profiles/flexarm.xml) selected by name; the code
// does not set QoS itself.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "dds/idl_types.hpp"

namespace eprosima::fastdds::dds {
class DomainParticipant;
class DomainParticipantListener;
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
  // RTPS participant id (it fixes the participant's ports, and its shared-memory port); < 0:
  // the lowest one that no live process holds and no killed process left a shared-memory
  // port for (ParticipantIdLease, participant_id.hpp): Fast DDS 2.9 can lose data sent to a
  // shared-memory port that a killed process held and a new one reopened.
  int participant_id = -1;

  // Deployment settings applied on top of the participant profile, so that one XML file
  // serves every host (see apply_deployment_environment()). Empty: the profile's own.
  //
  // IPv4 addresses that every UDPv4 transport of the profile is restricted to (its
  // interfaceWhiteList), e.g. {"10.0.0.5"}: the interface that faces the other hosts.
  std::vector<std::string> interface_whitelist;
  // Discovery servers of a CLIENT or SUPER_CLIENT profile, "host:port[;host:port...]" in the
  // format of ROS_DISCOVERY_SERVER (position i is the server started with
  // `fast-discovery-server -i i`; host may be a DNS name). Replaces the profile's list; ignored
  // (with a warning) by profiles that use another discovery protocol.
  std::string discovery_servers;
  // false: the profile's shared-memory transports are left out, and everything this
  // participant receives comes over its UDPv4 transports. For a reader that falls behind
  // many writers of one host (the recorder of a lab of rigs): in Fast DDS 2.9 a shared-memory
  // listener whose queue still holds a message from a process that has since exited cannot
  // open that process's segment any more and stops at it for good (docs/deployment.md).
  bool shared_memory = true;
  // The DDS partitions of this participant's publisher and subscriber (empty: the default
  // partition, as every other tool's). A lab of several rigs puts each rig's loop services in
  // "plant-P" and the learner and the recorder, which serve every rig, in "plant-*", so that
  // a rig's samples reach its own controller and estimator only (docs/many-rigs.md).
  std::vector<std::string> partitions;
  // true: the DdsParticipants of this process that share and have the same settings (domain,
  // profiles, participant id, transports, discovery servers, security) are one
  // DomainParticipant, one set of ports and threads, one shared-memory port; each adds its own
  // Publisher and Subscriber (its partitions). A process that serves several rigs
  // (node::runForPlants) has one participant for all of them. The first one's name and
  // listener are the participant's.
  bool share = false;
  // At least this many bytes for each shared-memory transport's segment (the buffers of what
  // this participant writes; 0: the profile's). A participant that writes for many rigs needs
  // more than one rig's: a segment that wraps while its buffers are still unread invalidates
  // them, and their samples are lost ("segment_size may be insufficient").
  std::uint32_t shm_segment_size = 0;
  // Receives the participant's discovery callbacks (participants, readers, writers) from the
  // moment it is enabled; must outlive the DdsParticipant. Null: none, or, when spdlog's
  // level is debug or lower, one that logs every discovery event at debug level.
  eprosima::fastdds::dds::DomainParticipantListener* listener = nullptr;

  // DDS Security (tools/lab secure-init). Empty: the participant is not secured. Otherwise the
  // directory that secure-init made, and the identity to use in it (plant, estimator,
  // controller, learner, recorder, supervisor or monitor): the participant authenticates with
  // builtin.PKI-DH (identities/<identity>.cert.pem, .key.pem, CA ca.cert.pem), is access-
  // controlled by builtin.Access-Permissions (governance.smime, permissions/<identity>.smime,
  // signed by the same CA) and encrypts with builtin.AES-GCM-GMAC as the governance says.
  std::string security_dir;
  std::string security_identity;
};

// The files a secured participant uses, in `dir` for `identity`.
struct SecurityFiles {
  std::string ca;           // identity CA and permissions CA
  std::string certificate;  // the identity's certificate
  std::string private_key;
  std::string governance;   // signed (S/MIME)
  std::string permissions;  // signed (S/MIME)
};
SecurityFiles security_files(const std::string& dir, const std::string& identity);

// Checks the security set-up before Fast DDS reads it, so that a failure names its file:
// every file exists and is readable, and the governance and permissions documents are
// S/MIME-signed by the CA and unaltered. Throws std::runtime_error naming the file and what is
// wrong ("permissions file '...' does not verify against the CA '...': altered, or signed by
// another CA"). Never returns on failure.
void check_security_files(const SecurityFiles& files);

// Fills the deployment settings of `options` from the environment:
//   FLEXARM_INTERFACE         comma-separated IPv4 addresses -> interface_whitelist
//   FLEXARM_DISCOVERY_SERVER  "host:port[;host:port...]"     -> discovery_servers
// An unset or empty variable leaves the field as it is. Throws std::invalid_argument naming
// the variable and the value when FLEXARM_INTERFACE holds something that is not an IPv4
// address.
void apply_deployment_environment(DdsOptions& options);

// RAII owner of a DomainParticipant (or, DdsOptions::share, of a share of one), with its own
// Publisher and Subscriber. Non-copyable, non-movable.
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
  // `participant_profile` is not defined in an explicitly given `profile_file`, when
  // `discovery_servers` cannot be parsed or resolved (naming it), when a type cannot be
  // registered, or when Fast DDS returns null for any entity (naming it).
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

  // Whether the participant has a shared-memory transport (its profile's, unless
  // DdsOptions::shared_memory took it out). Without one, the writers and readers made from it
  // are created with data-sharing off too (writer.cpp, reader.cpp), so everything this
  // participant sends or receives is a datagram of its UDP transports.
  bool shared_memory() const noexcept;

  // Blocks until every sample written by this participant's reliable writers has been
  // acknowledged by every matched reliable reader, or `timeout` has passed. True when all
  // were acknowledged. Called by a service before it exits, so that what it wrote last (a
  // trial record, EXPERIMENT_DONE) is still re-sent to a reader that lost it on the wire.
  // A reader of a process that died stays matched until its lease ends, and makes this wait
  // the whole timeout. Never throws.
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout) const noexcept;

 private:
  struct Domain;
  struct Entities;
  static std::shared_ptr<Domain> make_domain(const DdsOptions& options);
  std::shared_ptr<Entities> entities_;
};

}  // namespace flexarm::dds
