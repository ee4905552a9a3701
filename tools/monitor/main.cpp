// flexarm-monitor: a live terminal view of a running experiment, from any host of the domain.
//
//   flexarm-monitor [--config FILE] [--domain ID] [--profile XML] [--participant-profile NAME]
//                   [--plant-id ID] [--interval S] [--seconds S] [--once] [--json]
//                   [--security-dir DIR]
//
// Shows the participants and the hosts they run on (Fast DDS discovery, with the host, user
// and process every flexarm participant announces), the topics with their writers, readers
// and sample rates, the plant's current trial and phase, per iteration the max error on the
// arm encoder and on the estimate, the missed commands and the learner's update time, and the
// loop latency (sensor sample t to command t, both as received here). It reads every topic of
// the system with the topic's ordinary reader profile (best effort on the loop topics, so it
// never slows the loop down) and writes nothing.
//
// Without --once it redraws every --interval seconds (default 1) until Ctrl-C, or until
// --seconds have passed. --once: wait --seconds (default 3), print one view and exit. --json:
// the view as one JSON object per line (tools/monitor/monitor_state.hpp gives the keys).
// Defaults as the services': --domain from FLEXARM_DOMAIN, --profile from
// FASTRTPS_DEFAULT_PROFILES_FILE (else deploy/profiles/flexarm.xml), --participant-profile from
// FLEXARM_PARTICIPANT_PROFILE (else flexarm_participant); FLEXARM_INTERFACE and
// FLEXARM_DISCOVERY_SERVER as for the services (behind a discovery server use the profile
// flexarm_discovery_super_client, which is told about every participant).
// A secured lab (tools/lab run --secure): --security-dir DIR (default FLEXARM_SECURITY_DIR) is
// tools/lab secure-init's directory, and the monitor joins as its subscribe-only `monitor`
// identity; without it, the secured participants do not see the monitor nor it them.
// Exit status 0, 2 for bad options or config, 1 when DDS cannot be set up.
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <functional>
#include <iostream>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli/load_config.hpp"
#include "config/experiment_config.hpp"
#include "dds/participant.hpp"
#include "dds/reader.hpp"
#include "dds/topics.hpp"
#include "flexarm_idl/flexarm.h"
#include "flexarm_idl/names.hpp"
#include "monitor/monitor_state.hpp"
#include "reference/s_curve.hpp"

namespace {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
using flexarm::monitor::MonitorState;

std::atomic<bool> g_stop{false};
extern "C" void onSignal(int) { g_stop.store(true); }

double nowSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string envOr(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return (v != nullptr && *v != '\0') ? std::string(v) : fallback;
}

// The state and the one lock every thread takes to touch it.
struct Shared {
  std::mutex mutex;
  std::unique_ptr<MonitorState> state;
  rtps::GuidPrefix_t own;
};

std::string hex(const rtps::GuidPrefix_t& p) {
  std::ostringstream out;
  out << p;
  return out.str();
}

std::string hex(const rtps::GUID_t& g) {
  std::ostringstream out;
  out << g;
  return out.str();
}

// Discovery callbacks (Fast DDS's threads) into the state.
class DiscoveryListener : public fdds::DomainParticipantListener {
 public:
  explicit DiscoveryListener(Shared& shared) : shared_(shared) {}

  void on_participant_discovery(fdds::DomainParticipant*,
                                rtps::ParticipantDiscoveryInfo&& info) override {
    const std::string guid = hex(info.info.m_guid.guidPrefix);
    std::lock_guard<std::mutex> lock(shared_.mutex);
    if (!shared_.state) return;
    if (info.status == rtps::ParticipantDiscoveryInfo::REMOVED_PARTICIPANT ||
        info.status == rtps::ParticipantDiscoveryInfo::DROPPED_PARTICIPANT) {
      shared_.state->participantRemoved(guid);
      return;
    }
    flexarm::monitor::ParticipantInfo p;
    p.guid = guid;
    p.name = info.info.m_participantName.to_string();
    for (auto it = info.info.m_properties.begin(); it != info.info.m_properties.end(); ++it) {
      if (it->first() == fdds::parameter_policy_physical_data_host) p.host = it->second();
      if (it->first() == fdds::parameter_policy_physical_data_process) p.process = it->second();
    }
    auto add = [&p](const rtps::Locator_t& l) {
      if (l.kind != LOCATOR_KIND_UDPv4) return;
      const std::string a = rtps::IPLocator::toIPv4string(l);
      for (const std::string& seen : p.addresses)
        if (seen == a) return;
      p.addresses.push_back(a);
    };
    for (const rtps::Locator_t& l : info.info.metatraffic_locators.unicast) add(l);
    for (const rtps::Locator_t& l : info.info.default_locators.unicast) add(l);
    shared_.state->participantDiscovered(p);
  }

  void on_subscriber_discovery(fdds::DomainParticipant*,
                               rtps::ReaderDiscoveryInfo&& info) override {
    endpoint(info.info.guid(), info.info.topicName().to_string(), info.info.typeName().to_string(),
             false, info.status == rtps::ReaderDiscoveryInfo::REMOVED_READER);
  }

  void on_publisher_discovery(fdds::DomainParticipant*, rtps::WriterDiscoveryInfo&& info) override {
    endpoint(info.info.guid(), info.info.topicName().to_string(), info.info.typeName().to_string(),
             true, info.status == rtps::WriterDiscoveryInfo::REMOVED_WRITER);
  }

 private:
  void endpoint(const rtps::GUID_t& guid, const std::string& topic, const std::string& type,
                bool writer, bool removed) {
    std::lock_guard<std::mutex> lock(shared_.mutex);
    if (!shared_.state || guid.guidPrefix == shared_.own) return;
    if (removed) {
      shared_.state->endpointRemoved(hex(guid));
    } else {
      shared_.state->endpointDiscovered(hex(guid), hex(guid.guidPrefix), topic, type, writer);
    }
  }

  Shared& shared_;
};

// A reader on one topic whose own thread wakes as soon as samples arrive, stamps them with
// the receipt time and hands them to the state.
class Follower {
 public:
  virtual ~Follower() = default;
};

template <class T>
class TopicFollower final : public Follower {
 public:
  using Handler = std::function<void(MonitorState&, const T&, double)>;

  TopicFollower(flexarm::dds::DdsParticipant& participant, std::string_view topic, Shared& shared,
                Handler handler)
      : topic_(topic),
        shared_(shared),
        handler_(std::move(handler)),
        reader_(participant, topic, flexarm::dds::topic_spec(topic).reader_profile,
                flexarm::dds::ReaderMode::Queue),
        thread_([this] { loop(); }) {}

  ~TopicFollower() override {
    stop_.store(true);
    thread_.join();
  }

 private:
  void loop() {
    while (!stop_.load()) {
      const std::uint64_t seen = reader_.notifier().generation();
      std::vector<T> samples = reader_.drain();
      if (samples.empty()) {
        reader_.notifier().wait_for_change(seen, std::chrono::milliseconds(100));
        continue;
      }
      const double t = nowSeconds();
      std::lock_guard<std::mutex> lock(shared_.mutex);
      for (const T& s : samples) {
        shared_.state->sampleRead(topic_, t);
        if (handler_) handler_(*shared_.state, s, t);
      }
    }
  }

  const std::string topic_;
  Shared& shared_;
  const Handler handler_;
  flexarm::dds::Reader<T> reader_;
  std::atomic<bool> stop_{false};
  std::thread thread_;  // last: starts when everything above exists
};

Eigen::VectorXd asVector(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"flexarm-monitor: live view of a running flexarm-ilc experiment"};
  std::string config_path = FLEXARM_SOURCE_DIR "/deploy/config/paper.yaml";
  flexarm::dds::DdsOptions dds;
  dds.domain_id = std::atoi(envOr("FLEXARM_DOMAIN", "0").c_str());
  dds.profile_file =
      envOr("FASTRTPS_DEFAULT_PROFILES_FILE", FLEXARM_SOURCE_DIR "/deploy/profiles/flexarm.xml");
  dds.participant_profile = envOr("FLEXARM_PARTICIPANT_PROFILE", "flexarm_participant");
  // DDS Security: the subscribe-only monitor identity of tools/lab secure-init's directory.
  dds.security_dir = envOr("FLEXARM_SECURITY_DIR", "");
  std::uint32_t plant_id = 0;
  double interval_s = 1.0;
  double seconds = -1.0;
  bool once = false;
  bool json = false;
  app.add_option("--config", config_path, "experiment YAML (for the reference)")
      ->capture_default_str();
  app.add_option("--domain", dds.domain_id, "DDS domain id")
      ->check(CLI::Range(0, 232))
      ->capture_default_str();
  app.add_option("--profile", dds.profile_file, "Fast DDS XML profiles file")
      ->capture_default_str();
  app.add_option("--participant-profile", dds.participant_profile,
                 "participant profile in the XML file")
      ->capture_default_str();
  app.add_option("--plant-id", plant_id, "the plant to follow")->capture_default_str();
  app.add_option("--security-dir", dds.security_dir,
                 "DDS Security: tools/lab secure-init's directory; joins a secured lab as the "
                 "subscribe-only 'monitor' identity (default FLEXARM_SECURITY_DIR; empty: open)");
  app.add_option("--partition", dds.partitions,
                 "DDS partition to read in (repeatable; a run of several rigs: plant-* for "
                 "every rig, plant-P for one; default: none, a run of one rig)");
  app.add_option("--interval", interval_s, "seconds between two views")
      ->check(CLI::Range(0.05, 60.0))
      ->capture_default_str();
  app.add_option("--seconds", seconds, "stop after this many seconds (--once: default 3)")
      ->check(CLI::Range(0.0, 86400.0));
  app.add_flag("--once", once, "print one view after --seconds and exit");
  app.add_flag("--json", json, "print views as JSON, one object per line");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  if (once && seconds < 0.0) seconds = 3.0;

  flexarm::ExperimentConfig cfg;
  if (!flexarm::cli::loadConfigOrReport(config_path, cfg, "flexarm-monitor: ")) return 2;

  Shared shared;
  DiscoveryListener listener(shared);
  std::unique_ptr<flexarm::dds::DdsParticipant> participant;
  std::vector<std::unique_ptr<Follower>> followers;
  try {
    shared.state = std::make_unique<MonitorState>(
        flexarm::sampleSCurve(cfg.reference, cfg.sample_time).angle, plant_id, dds.domain_id);
    flexarm::dds::apply_deployment_environment(dds);
    dds.name = "flexarm-monitor-" + std::to_string(plant_id);
    if (!dds.security_dir.empty()) dds.security_identity = "monitor";
    dds.listener = &listener;
    {
      // Discovery may call back before the constructor returns; the own prefix is set under
      // the lock right after, and the monitor's own endpoints come later.
      participant = std::make_unique<flexarm::dds::DdsParticipant>(dds);
      std::lock_guard<std::mutex> lock(shared.mutex);
      shared.own = participant->native().guid().guidPrefix;
    }
    namespace topic = flexarm::dds::topic;
    auto& p = *participant;
    followers.push_back(std::make_unique<TopicFollower<ilc::SensorSample>>(
        p, topic::kSensor, shared, [](MonitorState& st, const ilc::SensorSample& s, double t) {
          st.sensor(s.plant_id(), s.trial(), s.index(), t);
        }));
    followers.push_back(std::make_unique<TopicFollower<ilc::ActuatorCommand>>(
        p, topic::kCommand, shared, [](MonitorState& st, const ilc::ActuatorCommand& c, double t) {
          st.command(c.plant_id(), c.trial(), c.index(), t);
        }));
    followers.push_back(std::make_unique<TopicFollower<ilc::ArmAngleEstimate>>(
        p, topic::kArmEstimate, shared, nullptr));
    followers.push_back(std::make_unique<TopicFollower<ilc::IlcInput>>(
        p, topic::kIlcInput, shared, [](MonitorState& st, const ilc::IlcInput& in, double t) {
          st.ilcInput(in.plant_id(), in.iteration(), t);
        }));
    followers.push_back(std::make_unique<TopicFollower<ilc::PlantTrial>>(
        p, topic::kPlantTrial, shared, [](MonitorState& st, const ilc::PlantTrial& r, double t) {
          st.plantTrial(r.plant_id(), r.trial(), r.outcome() == ilc::TRIAL_COMPLETED,
                        r.missed_commands(), asVector(r.theta_a_encoder()), t);
        }));
    followers.push_back(std::make_unique<TopicFollower<ilc::EstimateTrial>>(
        p, topic::kEstimateTrial, shared,
        [](MonitorState& st, const ilc::EstimateTrial& e, double t) {
          st.estimateTrial(e.plant_id(), e.trial(), asVector(e.theta_a_hat()), t);
        }));
    followers.push_back(std::make_unique<TopicFollower<ilc::TrialControl>>(
        p, topic::kTrialControl, shared, [](MonitorState& st, const ilc::TrialControl& c, double) {
          if (c.command() == ilc::TRIAL_RESET || c.command() == ilc::TRIAL_START)
            st.trialControl(c.plant_id(), c.trial(), ilc::name(c.purpose()), c.iteration());
        }));
    followers.push_back(std::make_unique<TopicFollower<ilc::TrialState>>(
        p, topic::kTrialState, shared, [](MonitorState& st, const ilc::TrialState& s, double) {
          st.trialState(s.plant_id(), s.trial(), ilc::name(s.phase()), s.index());
        }));
    followers.push_back(std::make_unique<TopicFollower<ilc::ServiceStatus>>(
        p, topic::kStatus, shared, [](MonitorState& st, const ilc::ServiceStatus& s, double t) {
          flexarm::monitor::ServiceView v;
          v.role = ilc::name(s.role());
          v.plant_id = s.plant_id();
          v.ready_trial = s.ready_trial();
          v.messages_in = s.messages_in();
          v.messages_out = s.messages_out();
          v.messages_rejected = s.messages_rejected();
          v.last_error = s.last_error().to_string();
          st.status(v, t);
        }));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "flexarm-monitor: %s\n", e.what());
    return 1;
  }

  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  const bool tty = !json && !once && isatty(STDOUT_FILENO) != 0;
  const double t0 = nowSeconds();
  auto show = [&] {
    flexarm::monitor::Snapshot s;
    {
      std::lock_guard<std::mutex> lock(shared.mutex);
      s = shared.state->snapshot(nowSeconds());
    }
    s.elapsed_s = nowSeconds() - t0;
    if (json) {
      std::cout << flexarm::monitor::toJson(s).dump() << std::endl;
    } else {
      if (tty) std::cout << "\x1b[H\x1b[2J";  // home, clear
      std::cout << flexarm::monitor::formatView(s) << std::flush;
    }
  };
  double next = t0 + (once ? seconds : interval_s);
  while (!g_stop.load()) {
    const double now = nowSeconds();
    if (seconds >= 0.0 && now - t0 >= seconds) break;
    if (!once && now >= next) {
      show();
      next += interval_s;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  show();
  followers.clear();
  {
    std::lock_guard<std::mutex> lock(shared.mutex);
    shared.state.reset();  // no discovery callback reaches a dead state from here on
  }
  participant.reset();
  return 0;
}
