// The page's CDR decoder (services/bridge/web/cdr.js) against Fast DDS's own serializer: each
// sample below is serialized by its PubSubType, as a DataWriter puts it on the wire (and as
// the bridge forwards it), and decoded by cdr.js under Node (tools/npm/cdr_check.mjs), which
// must give back every field exactly. The values are chosen for the alignment rules of XCDR1:
// strings of odd length before sequences of doubles, an empty sequence, negative and tiny
// numbers, 64-bit stamps above 2^32.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "dds/idl_types.hpp"
#include "e2e_support.hpp"

namespace fs = std::filesystem;

namespace {

template <class T>
std::string cdrHex(const T& sample) {
  typename flexarm::dds::IdlType<T>::PubSubType type;
  T copy = sample;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&copy)());
  EXPECT_TRUE(type.serialize(&copy, &payload));
  std::string hex;
  char buf[3];
  for (std::uint32_t i = 0; i < payload.length; ++i) {
    std::snprintf(buf, sizeof buf, "%02x", payload.data[i]);
    hex += buf;
  }
  return hex;
}

template <class T>
nlohmann::json testCase(const std::string& name, const T& sample, nlohmann::json expected) {
  return {{"name", name},
          {"type", std::string(flexarm::dds::IdlType<T>::kTypeName)},
          {"hex", cdrHex(sample)},
          {"expected", std::move(expected)}};
}

TEST(PageCdr, DecodesWhatFastDdsSerializes) {
  nlohmann::json cases = nlohmann::json::array();

  ilc::SensorSample s;
  s.plant_id(3);
  s.trial(-1);
  s.attempt(2);
  s.index(375);
  s.stamp_ns(0x1234'5678'9abcULL);
  s.theta_m(-1.25e-3);
  s.arm_acc(42.5);
  s.theta_a_encoder(1.4999999999999998);
  cases.push_back(testCase("sensor", s,
                           {{"plant_id", 3},
                            {"trial", -1},
                            {"attempt", 2},
                            {"index", 375},
                            {"stamp_ns", 0x1234'5678'9abcULL},
                            {"theta_m", -1.25e-3},
                            {"arm_acc", 42.5},
                            {"theta_a_encoder", 1.4999999999999998}}));

  ilc::ActuatorCommand c;
  c.plant_id(0);
  c.trial(7);
  c.attempt(1);
  c.index(12);
  c.sensor_stamp_ns(987654321012ULL);
  c.u_fb(0.5);
  c.u_ilc(-0.125);
  c.u(0.375);
  cases.push_back(testCase("command", c,
                           {{"trial", 7},
                            {"index", 12},
                            {"sensor_stamp_ns", 987654321012ULL},
                            {"u_fb", 0.5},
                            {"u_ilc", -0.125},
                            {"u", 0.375}}));

  ilc::ArmAngleEstimate e;
  e.plant_id(1);
  e.trial(4);
  e.attempt(3);
  e.index(99);
  e.theta_a_hat(0.7071067811865476);
  cases.push_back(testCase("estimate", e,
                           {{"plant_id", 1},
                            {"trial", 4},
                            {"attempt", 3},
                            {"index", 99},
                            {"theta_a_hat", 0.7071067811865476}}));

  ilc::IlcInput in;
  in.plant_id(2);
  in.iteration(5);
  in.sample_time(0.016);
  in.u({0.1, -0.2, 3e-12});
  in.purpose(ilc::TRIAL_ADJOINT);
  in.learning_iteration(4);
  cases.push_back(testCase("ilc_input", in,
                           {{"plant_id", 2},
                            {"iteration", 5},
                            {"sample_time", 0.016},
                            {"u", {0.1, -0.2, 3e-12}},
                            {"purpose", "TRIAL_ADJOINT"},
                            {"learning_iteration", 4}}));

  ilc::PlantTrial p;
  p.plant_id(0);
  p.trial(3);
  p.attempt(2);
  p.outcome(ilc::TRIAL_ABORTED);
  p.start_ns(1'700'000'000'123'456'789ULL);
  p.end_ns(1'700'000'006'123'456'789ULL);
  p.missed_commands(17);
  p.reason("stop");  // 5 bytes with the NUL: the next sequence's doubles need padding
  p.theta_m({1.0, 2.0});
  p.arm_acc({});
  p.theta_a_encoder({-0.5, 0.25, 1e-300});
  p.u({6.0});
  cases.push_back(testCase("plant_trial", p,
                           {{"trial", 3},
                            {"attempt", 2},
                            {"outcome", "TRIAL_ABORTED"},
                            {"start_ns", 1'700'000'000'123'456'789ULL},
                            {"end_ns", 1'700'000'006'123'456'789ULL},
                            {"missed_commands", 17},
                            {"reason", "stop"},
                            {"theta_m", {1.0, 2.0}},
                            {"arm_acc", nlohmann::json::array()},
                            {"theta_a_encoder", {-0.5, 0.25, 1e-300}},
                            {"u", {6.0}}}));

  ilc::EstimateTrial t;
  t.plant_id(0);
  t.trial(12);
  t.attempt(1);
  t.estimator("accelerometer");  // 14 bytes with the NUL
  t.theta_a_hat({0.0, 0.001, 1.5});
  t.missing({3, 7});
  cases.push_back(testCase("estimate_trial", t,
                           {{"trial", 12},
                            {"estimator", "accelerometer"},
                            {"theta_a_hat", {0.0, 0.001, 1.5}},
                            {"missing", {3, 7}}}));

  ilc::TrialControl tc;
  tc.plant_id(0);
  tc.trial(-1);
  tc.attempt(2);
  tc.command(ilc::TRIAL_RESET);
  tc.samples(375);
  tc.purpose(ilc::TRIAL_LEARNING);
  tc.iteration(-1);
  cases.push_back(testCase("trial_control", tc,
                           {{"plant_id", 0},
                            {"trial", -1},
                            {"attempt", 2},
                            {"command", "TRIAL_RESET"},
                            {"samples", 375},
                            {"purpose", "TRIAL_LEARNING"},
                            {"iteration", -1}}));
  tc.command(ilc::EXPERIMENT_DONE);
  cases.push_back(testCase("experiment_done", tc, {{"command", "EXPERIMENT_DONE"}}));

  ilc::TrialState st;
  st.plant_id(4);
  st.trial(20);
  st.attempt(1);
  st.phase(ilc::PHASE_COMPLETED);
  st.index(375);
  cases.push_back(
      testCase("trial_state", st,
               {{"plant_id", 4}, {"trial", 20}, {"phase", "PHASE_COMPLETED"}, {"index", 375}}));

  const fs::path file = fs::path(::testing::TempDir()) / "flexarm_page_cdr_cases.json";
  std::ofstream(file) << cases.dump(1);
  const std::string script = std::string(FLEXARM_NPM_DIR) + "/cdr_check.mjs";
  ASSERT_TRUE(fs::exists(script)) << script << " (CMake copies tools/npm/*.mjs there)";
  const flexarm::e2e::CommandResult r = flexarm::e2e::runCommand(
      "node '" + script + "' '" FLEXARM_SOURCE_DIR "/services/bridge/web/cdr.js' '" +
      file.string() + "'");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find(std::to_string(cases.size()) + " cases, 0 failed"), std::string::npos)
      << r.out;
}

}  // namespace
