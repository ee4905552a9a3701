#include "dds/topics.hpp"

#include <stdexcept>
#include <string>

namespace flexarm::dds {

namespace {

constexpr std::array<TopicSpec, kTopicCount> kTopics{{
    {topic::kSensor, "ilc::SensorSample", profile::kLoopWriter, profile::kLoopReader},
    {topic::kCommand, "ilc::ActuatorCommand", profile::kLoopWriter, profile::kLoopReader},
    {topic::kArmEstimate, "ilc::ArmAngleEstimate", profile::kLoopWriter, profile::kLoopReader},
    {topic::kIlcInput, "ilc::IlcInput", profile::kTrialRecordWriter, profile::kTrialReader},
    {topic::kPlantTrial, "ilc::PlantTrial", profile::kTrialRecordWriter, profile::kTrialReader},
    {topic::kEstimateTrial, "ilc::EstimateTrial", profile::kTrialRecordWriter,
     profile::kTrialReader},
    {topic::kCommandTrial, "ilc::CommandTrial", profile::kTrialRecordWriter,
     profile::kTrialReader},
    {topic::kTrialControl, "ilc::TrialControl", profile::kControlWriter, profile::kControlReader},
    {topic::kTrialState, "ilc::TrialState", profile::kControlWriter, profile::kControlReader},
    {topic::kStatus, "ilc::ServiceStatus", profile::kStatusWriter, profile::kStatusReader},
    {topic::kPlantDiagnostics, "ilc::PlantDiagnostics", profile::kControlWriter,
     profile::kControlReader},
}};

}  // namespace

const std::array<TopicSpec, kTopicCount>& all_topics() noexcept { return kTopics; }

const TopicSpec* find_topic_spec(std::string_view name) noexcept {
  for (const TopicSpec& spec : kTopics) {
    if (spec.name == name) {
      return &spec;
    }
  }
  return nullptr;
}

const TopicSpec& topic_spec(std::string_view name) {
  const TopicSpec* spec = find_topic_spec(name);
  if (spec == nullptr) {
    throw std::invalid_argument("unknown topic '" + std::string(name) + "'");
  }
  return *spec;
}

}  // namespace flexarm::dds
