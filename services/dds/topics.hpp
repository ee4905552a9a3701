// Topic names and the QoS profile names used on each topic.
//
// The profiles themselves live in deploy/profiles/flexarm.xml; this header only names them,
// so that changing a QoS means editing the XML and changing which profile a topic uses means
// editing the table in topics.cpp.
#pragma once

#include <array>
#include <string_view>

namespace flexarm::dds {

namespace topic {
// Loop topics: one sample per control period, small, unkeyed.
inline constexpr std::string_view kSensor = "flexarm/sensor";             // ilc::SensorSample
inline constexpr std::string_view kCommand = "flexarm/command";           // ilc::ActuatorCommand
inline constexpr std::string_view kArmEstimate = "flexarm/arm_estimate";  // ilc::ArmAngleEstimate
// Trial-level topics: one sample per trial and plant, keyed by plant id.
inline constexpr std::string_view kIlcInput = "flexarm/ilc_input";            // ilc::IlcInput
inline constexpr std::string_view kPlantTrial = "flexarm/plant_trial";        // ilc::PlantTrial
inline constexpr std::string_view kEstimateTrial = "flexarm/estimate_trial";  // ilc::EstimateTrial
inline constexpr std::string_view kCommandTrial = "flexarm/command_trial";    // ilc::CommandTrial
// Experiment control and health.
inline constexpr std::string_view kTrialControl = "flexarm/trial_control";  // ilc::TrialControl
inline constexpr std::string_view kTrialState = "flexarm/trial_state";      // ilc::TrialState
inline constexpr std::string_view kStatus = "flexarm/status";               // ilc::ServiceStatus
// Realtime loop timing of a plant (rate, latency, misses): ilc::PlantDiagnostics.
inline constexpr std::string_view kPlantDiagnostics = "flexarm/plant_diagnostics";
}  // namespace topic

namespace profile {
// Participant profiles.
inline constexpr std::string_view kParticipant = "flexarm_participant";
inline constexpr std::string_view kParticipantLoopback = "flexarm_participant_loopback";
// UDPv4 on 127.0.0.1 only, no shared memory, no data-sharing (flexarm-run --capture).
inline constexpr std::string_view kParticipantUdpLoopback = "flexarm_participant_udp_loopback";
// Endpoint profiles. Each writer profile has a reader profile it matches.
inline constexpr std::string_view kLoopWriter = "loop_writer";  // best effort, volatile
inline constexpr std::string_view kLoopReader = "loop_reader";  // best effort, keep last 32
// Best effort, keep last 4096, no data-sharing: the recorder on loop topics.
inline constexpr std::string_view kRecorderReader = "recorder_reader";
inline constexpr std::string_view kTrialWriter = "trial_writer";  // reliable, transient local
inline constexpr std::string_view kTrialReader = "trial_reader";
// plant_trial, estimate_trial, command_trial, ilc_input: as trial_writer with the last 32
// records per plant kept.
inline constexpr std::string_view kTrialRecordWriter = "trial_record_writer";
// The recorder on those topics: takes that history (back-fill on restart).
inline constexpr std::string_view kRecorderTrialReader = "recorder_trial_reader";
inline constexpr std::string_view kControlWriter = "control_writer";  // reliable, keep last 32
inline constexpr std::string_view kControlReader = "control_reader";
// The plant on trial_control: VOLATILE, so that a restarted plant replays no RESET/START.
inline constexpr std::string_view kPlantControlReader = "plant_control_reader";
inline constexpr std::string_view kStatusWriter = "status_writer";  // reliable, keep last 1
inline constexpr std::string_view kStatusReader = "status_reader";
}  // namespace profile

// One row of the topic table: what a topic carries and which profiles its endpoints use.
struct TopicSpec {
  std::string_view name;            // e.g. "flexarm/sensor"
  std::string_view type_name;       // the registered DDS type name, e.g. "ilc::SensorSample"
  std::string_view writer_profile;  // data_writer profile every writer of the topic uses
  std::string_view reader_profile;  // data_reader profile of an ordinary (non-recorder) reader
};

inline constexpr std::size_t kTopicCount = 11;

// All topics of the system, in the order of the namespace `topic` above. Never throws.
const std::array<TopicSpec, kTopicCount>& all_topics() noexcept;

// The row for a topic name, or nullptr when the name is not one of the system's topics
// (tests and tools may use private topic names). Never throws.
const TopicSpec* find_topic_spec(std::string_view name) noexcept;

// The row for a topic name. Throws std::invalid_argument naming the topic when it is unknown.
const TopicSpec& topic_spec(std::string_view name);

}  // namespace flexarm::dds
