// MonitorState: what flexarm-monitor shows, from discovery events and stamped samples. Every
// expected value is derived in a comment from the inputs; times are exact binary fractions
// where equality is asserted, otherwise the tolerance is stated.
#include "monitor/monitor_state.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace flexarm::monitor {
namespace {

Eigen::VectorXd ramp(int n1) { return Eigen::VectorXd::LinSpaced(n1, 0.0, 1.0); }

ParticipantInfo participant(const std::string& guid, const std::string& name,
                            const std::string& host, const std::string& address) {
  ParticipantInfo p;
  p.guid = guid;
  p.name = name;
  p.host = host;
  p.addresses = {address};
  return p;
}

TEST(MonitorState, RejectsAReferenceTooShortOrANonPositiveWindow) {
  EXPECT_THROW(MonitorState(Eigen::VectorXd::Zero(1), 0, 0), std::invalid_argument);
  EXPECT_THROW(MonitorState(ramp(5), 0, 0, 0.0), std::invalid_argument);
}

TEST(MonitorState, GroupsParticipantsByHostAndForgetsRemovedOnes) {
  MonitorState st(ramp(5), 0, 7);
  st.participantDiscovered(participant("01", "flexarm-plant-0", "rig", "10.0.0.1"));
  st.participantDiscovered(participant("02", "flexarm-controller-0", "rig", "10.0.0.1"));
  st.participantDiscovered(participant("03", "flexarm-learner-0", "lab", "10.0.0.2"));
  st.endpointDiscovered("03.1", "03", "flexarm/ilc_input", "ilc::IlcInput", true);
  Snapshot s = st.snapshot(1.0);
  EXPECT_EQ(s.domain_id, 7);
  ASSERT_EQ(s.participants.size(), 3u);
  EXPECT_EQ(s.participants[0].name, "flexarm-controller-0");  // sorted by name
  ASSERT_EQ(s.hosts.size(), 2u);
  EXPECT_EQ(s.hosts.at("rig [10.0.0.1]").size(), 2u);
  EXPECT_EQ(s.hosts.at("lab [10.0.0.2]"), std::vector<std::string>{"flexarm-learner-0"});
  ASSERT_EQ(s.topics.size(), 1u);
  EXPECT_EQ(s.topics[0].writers, 1);

  // Removing the learner removes its writer too.
  st.participantRemoved("03");
  s = st.snapshot(2.0);
  EXPECT_EQ(s.participants.size(), 2u);
  EXPECT_EQ(s.hosts.count("lab [10.0.0.2]"), 0u);
  EXPECT_TRUE(s.topics.empty());
}

TEST(MonitorState, HostLabelNamesHostAndAddresses) {
  EXPECT_EQ(hostLabel(participant("1", "a", "rig", "10.0.0.1")), "rig [10.0.0.1]");
  ParticipantInfo p;
  EXPECT_EQ(hostLabel(p), "unknown host");
  p.addresses = {"10.0.0.1", "127.0.0.1"};
  EXPECT_EQ(hostLabel(p), "[10.0.0.1, 127.0.0.1]");
}

TEST(MonitorState, CountsWritersAndReadersPerTopicAndStatisticsTopicsApart) {
  MonitorState st(ramp(5), 0, 0);
  st.endpointDiscovered("1.1", "1", "flexarm/sensor", "ilc::SensorSample", true);
  st.endpointDiscovered("2.1", "2", "flexarm/sensor", "ilc::SensorSample", false);
  st.endpointDiscovered("3.1", "3", "flexarm/sensor", "ilc::SensorSample", false);
  st.endpointDiscovered("1.2", "1", "_fastdds_statistics_network_latency", "x", true);
  st.endpointDiscovered("1.3", "1", "_fastdds_statistics_history2history_latency", "x", true);
  st.endpointRemoved("3.1");
  const Snapshot s = st.snapshot(0.0);
  ASSERT_EQ(s.topics.size(), 1u);
  EXPECT_EQ(s.topics[0].name, "flexarm/sensor");
  EXPECT_EQ(s.topics[0].type, "ilc::SensorSample");
  EXPECT_EQ(s.topics[0].writers, 1);
  EXPECT_EQ(s.topics[0].readers, 1);  // 2 discovered, 1 removed
  EXPECT_EQ(s.statistics_topics, 2u);
}

TEST(MonitorState, RateIsSamplesInTheWindowOverTheWindow) {
  MonitorState st(ramp(5), 0, 0, 2.0);
  // 300 samples 1/64 s apart from t = 0: the last 2 s at now = 299/64 hold t >= 299/64 - 2,
  // i.e. samples 171 .. 299 (171/64 = 2.671875 >= 2.671875): 129 samples, 64.5 Hz.
  for (int i = 0; i < 300; ++i) st.sampleRead("flexarm/sensor", i / 64.0);
  const Snapshot s = st.snapshot(299 / 64.0);
  ASSERT_EQ(s.topics.size(), 1u);
  EXPECT_EQ(s.topics[0].samples, 300u);
  EXPECT_DOUBLE_EQ(s.topics[0].rate_hz, 129 / 2.0);
  // Long after the last sample the rate falls to 0, the count stays.
  const Snapshot later = st.snapshot(100.0);
  EXPECT_EQ(later.topics[0].rate_hz, 0.0);
  EXPECT_EQ(later.topics[0].samples, 300u);
}

TEST(MonitorState, LoopLatencyIsCommandReceiptMinusSensorReceipt) {
  MonitorState st(ramp(5), 0, 0, 10.0);
  // Samples t = 0..9 at 1 + t/64 s, each command 100 us * (t + 1) later: latencies 100 ..
  // 1000 us. Nearest rank: p50 = 5th = 500 us, p99 = 10th = 1000 us, max 1000 us.
  for (std::uint32_t t = 0; t < 10; ++t) {
    const double ts = 1.0 + t / 64.0;
    st.sensor(0, 2, t, ts);
    st.command(0, 2, t, ts + 100e-6 * (t + 1));
  }
  st.sensor(0, 2, 10, 1.0 + 10 / 64.0);  // not answered
  st.command(0, 2, 11, 1.2);             // no sensor sample: ignored
  st.command(1, 2, 0, 1.2);              // another plant: ignored
  const Snapshot s = st.snapshot(1.25);
  EXPECT_EQ(s.loop.samples, 11u);
  EXPECT_EQ(s.loop.answered, 10u);
  // Tolerance 1e-6 us: the differences of the stamps are not exact binary fractions.
  EXPECT_NEAR(*s.loop.latency_p50_us, 500.0, 1e-6);
  EXPECT_NEAR(*s.loop.latency_p99_us, 1000.0, 1e-6);
  EXPECT_NEAR(*s.loop.latency_max_us, 1000.0, 1e-6);
  // The sensor's last sample sets the plant's position while no TrialState has come.
  ASSERT_TRUE(s.plant.has_value());
  EXPECT_EQ(s.plant->trial, 2);
  EXPECT_EQ(s.plant->index, 10u);
}

TEST(MonitorState, IterationErrorsRatioMissesAndLearnerUpdateTime) {
  // r = 0, 0.25, 0.5, 0.75, 1 (N = 4). Trial 0: encoder r + (0, 0.1, -0.2, 0, 0): max|e| over
  // t = 1..4 is 0.2. Trial 1: r + 0.05 at t = 3: max 0.05, ratio 0.05 / 0.2 = 0.25.
  const Eigen::VectorXd r = ramp(5);
  MonitorState st(r, 0, 0);
  Eigen::VectorXd y0 = r;
  y0(1) += 0.1;
  y0(2) -= 0.2;
  Eigen::VectorXd y1 = r;
  y1(3) += 0.05;
  st.plantTrial(0, 0, true, 0, y0, 2.0);
  st.estimateTrial(0, 0, y1, 2.0078125);  // estimate: max 0.05
  st.ilcInput(0, 1, 2.015625);            // 15.625 ms after the PlantTrial, 7.8125 after the later
  st.plantTrial(0, 1, true, 3, y1, 3.0);
  st.plantTrial(1, 1, true, 9, y0, 3.0);  // another plant: ignored
  st.trialState(0, 1, "completed", 4);
  const Snapshot s = st.snapshot(3.5);
  ASSERT_EQ(s.iterations.size(), 2u);
  // Tolerance 1e-15 rad: r + 0.05 - r is 0.05 only to rounding.
  EXPECT_NEAR(*s.iterations[0].max_error_encoder, 0.2, 1e-15);
  EXPECT_NEAR(*s.iterations[0].max_error_estimate, 0.05, 1e-15);
  EXPECT_DOUBLE_EQ(*s.iterations[0].ratio, 1.0);
  EXPECT_DOUBLE_EQ(*s.iterations[0].learner_update_ms, 7.8125);
  EXPECT_NEAR(*s.iterations[1].max_error_encoder, 0.05, 1e-15);
  EXPECT_NEAR(*s.iterations[1].ratio, 0.25, 1e-14);
  EXPECT_EQ(*s.iterations[1].missed_commands, 3u);
  EXPECT_FALSE(s.iterations[1].max_error_estimate.has_value());
  EXPECT_FALSE(s.iterations[1].learner_update_ms.has_value());
  EXPECT_EQ(s.loop.missed_commands, 3u);
  EXPECT_DOUBLE_EQ(*s.last_learner_update_ms, 7.8125);
  ASSERT_TRUE(s.plant.has_value());
  EXPECT_EQ(s.plant->phase, "completed");
  EXPECT_EQ(s.plant->trial, 1);
}

TEST(MonitorState, ARecordOfAnotherLengthGivesNoError) {
  MonitorState st(ramp(5), 0, 0);
  st.plantTrial(0, 0, true, 0, Eigen::VectorXd::Zero(4), 1.0);
  const Snapshot s = st.snapshot(1.0);
  ASSERT_EQ(s.iterations.size(), 1u);
  EXPECT_FALSE(s.iterations[0].max_error_encoder.has_value());
}

TEST(MonitorState, ServicesShowTheirLastStatusAndItsAge) {
  MonitorState st(ramp(5), 0, 0);
  ServiceView v;
  v.role = "learner";
  v.ready_trial = 3;
  v.messages_rejected = 1;
  v.last_error = "plant_trial: trial = 9: future";
  st.status(v, 1.0);
  v.ready_trial = 4;
  st.status(v, 1.5);
  const Snapshot s = st.snapshot(2.0);
  ASSERT_EQ(s.services.size(), 1u);
  EXPECT_EQ(s.services[0].ready_trial, 4);
  EXPECT_DOUBLE_EQ(s.services[0].age_s, 0.5);
}

TEST(MonitorState, JsonHasEveryKeyAndNullForWhatIsUnknown) {
  MonitorState st(ramp(5), 0, 3);
  st.participantDiscovered(participant("01", "flexarm-plant-0", "rig", "10.0.0.1"));
  st.plantTrial(0, 0, false, 0, ramp(5), 1.0);  // aborted: no error
  const nlohmann::json j = toJson(st.snapshot(1.0));
  for (const char* key :
       {"elapsed_s", "domain_id", "participants", "hosts", "topics", "statistics_topics", "plant",
        "iterations", "loop", "last_learner_update_ms", "services"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["domain_id"], 3);
  EXPECT_EQ(j["participants"][0]["name"], "flexarm-plant-0");
  EXPECT_EQ(j["hosts"]["rig [10.0.0.1]"][0], "flexarm-plant-0");
  EXPECT_TRUE(j["plant"].is_null());
  EXPECT_TRUE(j["iterations"][0]["max_error_encoder"].is_null());
  EXPECT_FALSE(j["iterations"][0]["completed"].get<bool>());
  EXPECT_TRUE(j["loop"]["latency_p50_us"].is_null());
  EXPECT_TRUE(j["last_learner_update_ms"].is_null());
}

// ilc.law model_free: the TrialControl says which trial is the adjoint trial of which
// iteration; the plant line, the iteration table and the JSON say so. Other trials stay
// learning trials of their own number.
TEST(MonitorState, AdjointTrialsAreShownWithTheirLearningIteration) {
  MonitorState st(ramp(5), 0, 0);
  st.trialControl(0, 0, "learning", 0);
  st.plantTrial(0, 0, true, 0, ramp(5), 1.0);
  st.trialControl(0, 1, "adjoint", 0);
  st.trialControl(1, 1, "learning", 7);  // another plant's: ignored
  st.trialState(0, 1, "running", 12);
  st.plantTrial(0, 2, true, 0, ramp(5), 3.0);  // no TrialControl seen
  const Snapshot s = st.snapshot(4.0);
  ASSERT_TRUE(s.plant);
  EXPECT_EQ(s.plant->purpose, "adjoint");
  EXPECT_EQ(s.plant->learning_iteration, 0);
  ASSERT_EQ(s.iterations.size(), 3u);
  EXPECT_EQ(s.iterations[1].purpose, "adjoint");
  EXPECT_EQ(s.iterations[1].learning_iteration, 0);
  EXPECT_EQ(s.iterations[2].purpose, "learning");
  EXPECT_EQ(s.iterations[2].learning_iteration, 2);
  const nlohmann::json j = toJson(s);
  EXPECT_EQ(j["plant"]["purpose"], "adjoint");
  EXPECT_EQ(j["iterations"][1]["learning_iteration"], 0);
  const std::string view = formatView(s);
  EXPECT_NE(view.find("trial 1 (adjoint trial of iteration 0), running, sample 12"),
            std::string::npos)
      << view;
  EXPECT_NE(view.find("1 (adj 0)"), std::string::npos) << view;
}

TEST(MonitorState, ViewShowsHostsTopicsIterationsAndServices) {
  MonitorState st(ramp(5), 0, 0);
  st.participantDiscovered(participant("01", "flexarm-plant-0", "rig", "10.0.0.1"));
  st.endpointDiscovered("01.1", "01", "flexarm/sensor", "ilc::SensorSample", true);
  st.sampleRead("flexarm/sensor", 1.0);
  st.plantTrial(0, 0, true, 0, ramp(5), 1.0);
  ServiceView v;
  v.role = "plant";
  st.status(v, 1.0);
  const std::string text = formatView(st.snapshot(1.0), 80);
  EXPECT_NE(text.find("rig [10.0.0.1]: flexarm-plant-0"), std::string::npos) << text;
  EXPECT_NE(text.find("flexarm/sensor"), std::string::npos) << text;
  EXPECT_NE(text.find("0.0000e+00"), std::string::npos) << text;  // trial 0 tracks r exactly
  EXPECT_NE(text.find("plant      plant 0"), std::string::npos) << text;
  EXPECT_EQ(text.find('\x1b'), std::string::npos);  // no control characters
}

}  // namespace
}  // namespace flexarm::monitor
