// The DDS test environment: domain id and profiles file from FLEXARM_TEST_DOMAIN and
// FLEXARM_PROFILES (set by ctest), with the build's values when run by hand.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "dds/participant.hpp"
#include "dds/topics.hpp"

namespace flexarm::dds::testing {

inline int test_domain() {
  const char* text = std::getenv("FLEXARM_TEST_DOMAIN");
  return text != nullptr ? std::atoi(text) : FLEXARM_DEFAULT_TEST_DOMAIN;
}

inline std::string test_profiles() {
  const char* text = std::getenv("FLEXARM_PROFILES");
  return text != nullptr ? std::string(text) : std::string(FLEXARM_SOURCE_PROFILES);
}

// Options of a loopback-only participant on the test domain.
inline DdsOptions loopback_options(const std::string& name) {
  DdsOptions options;
  options.domain_id = test_domain();
  options.profile_file = test_profiles();
  options.participant_profile = std::string(profile::kParticipantLoopback);
  options.name = name;
  return options;
}

// A topic name private to the running test, e.g. "test/PubSub.LoopSamples/sensor".
inline std::string test_topic(const std::string& suffix) {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return "test/" + std::string(info->test_suite_name()) + "." + info->name() + "/" + suffix;
}

}  // namespace flexarm::dds::testing
