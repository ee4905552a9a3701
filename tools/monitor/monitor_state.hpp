// MonitorState: what flexarm-monitor knows about a running experiment, built from discovery
// events and the samples it reads, and rendered as a terminal view or as JSON. No DDS here:
// the caller decodes (tools/monitor/main.cpp) and stamps every event with its receipt time.
//
// Times are seconds on one monotonic clock (the caller's); the state never reads a clock.
// Rates are samples per second over the last `rate_window_s` seconds. Loop latency is, per
// sample t of a trial, receipt of ActuatorCommand t minus receipt of SensorSample t, both at
// the monitor (so it does not depend on the hosts' clocks). The learner update time is receipt
// of U(k+1) minus receipt of the later of trial k's PlantTrial and EstimateTrial.
//
// Not thread-safe: one thread at a time (main.cpp holds a mutex).
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <deque>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace flexarm::monitor {

struct ParticipantInfo {
  std::string guid;                    // GUID prefix, hex
  std::string name;                    // e.g. "flexarm-plant-0"
  std::string host;                    // Fast DDS physical data (host name), may be empty
  std::string process;                 // Fast DDS physical data (process id), may be empty
  std::vector<std::string> addresses;  // IPv4 unicast addresses it announced
};

struct TopicView {
  std::string name;
  std::string type;
  int writers = 0;            // discovered remote writers
  int readers = 0;            // discovered remote readers (the monitor's own not counted)
  std::uint64_t samples = 0;  // read by the monitor
  double rate_hz = 0.0;
};

struct IterationView {
  int iteration = 0;
  std::optional<double> max_error_encoder;   // [rad] max_{t=1..N} |r(t) - theta_a_encoder(t)|
  std::optional<double> max_error_estimate;  // [rad] the same on the EstimateTrial
  std::optional<double> ratio;               // max_error_encoder / trial 0's
  std::optional<std::uint32_t> missed_commands;
  std::optional<double> learner_update_ms;  // PlantTrial/EstimateTrial k -> U(k+1)
  bool completed = false;
  // What the trial is for (its TrialControl): "learning", or "adjoint" (ilc.law model_free:
  // the trial that measures the gradient of learning iteration learning_iteration).
  std::string purpose = "learning";
  int learning_iteration = 0;  // the trial number until a TrialControl says otherwise
};

struct ServiceView {
  std::string role;
  std::uint32_t plant_id = 0;
  std::int32_t ready_trial = -1;
  std::uint64_t messages_in = 0;
  std::uint64_t messages_out = 0;
  std::uint64_t messages_rejected = 0;
  std::string last_error;
  double age_s = 0.0;  // since its last status
};

struct LoopView {
  std::uint64_t samples = 0;   // sensor samples read in the latency window
  std::uint64_t answered = 0;  // of those, answered by a command the monitor read
  std::optional<double> latency_p50_us;
  std::optional<double> latency_p99_us;
  std::optional<double> latency_max_us;
  std::uint64_t missed_commands = 0;  // sum of PlantTrial.missed_commands (realtime clock)
};

struct PlantView {
  std::uint32_t plant_id = 0;
  std::int32_t trial = -1;
  std::string phase;
  std::uint32_t index = 0;
  std::string purpose = "learning";      // of the trial (IterationView::purpose)
  std::int32_t learning_iteration = -1;  // the trial's learning iteration; -1 unknown
};

struct Snapshot {
  double elapsed_s = 0.0;
  int domain_id = 0;
  std::vector<ParticipantInfo> participants;              // alive, sorted by name
  std::map<std::string, std::vector<std::string>> hosts;  // host label -> participant names
  std::vector<TopicView> topics;                          // sorted by name
  std::size_t statistics_topics = 0;  // Fast DDS statistics topics discovered (_fastdds_*)
  std::optional<PlantView> plant;
  std::vector<IterationView> iterations;  // ascending
  LoopView loop;
  std::optional<double> last_learner_update_ms;
  std::vector<ServiceView> services;  // sorted by role
};

class MonitorState {
 public:
  // `reference`: r(t), t = 0 .. N (the S-curve of the experiment's config); size >= 2.
  // `plant_id`: the plant whose trials are followed. Throws std::invalid_argument when the
  // reference has fewer than 2 samples or rate_window_s is not positive.
  MonitorState(Eigen::VectorXd reference, std::uint32_t plant_id, int domain_id,
               double rate_window_s = 2.0);

  // Discovery. A participant seen again replaces its entry; removal forgets it and its
  // endpoints. Endpoints are counted per topic (`own` true: the monitor's own, not counted).
  void participantDiscovered(const ParticipantInfo& p);
  void participantRemoved(const std::string& guid);
  void endpointDiscovered(const std::string& endpoint_guid, const std::string& participant_guid,
                          const std::string& topic, const std::string& type, bool writer);
  void endpointRemoved(const std::string& endpoint_guid);

  // Samples, with their receipt time `t` [s]. `topic` is the DDS topic name.
  void sampleRead(const std::string& topic, double t);
  void sensor(std::uint32_t plant_id, std::int32_t trial, std::uint32_t index, double t);
  void command(std::uint32_t plant_id, std::int32_t trial, std::uint32_t index, double t);
  void trialState(std::uint32_t plant_id, std::int32_t trial, const std::string& phase,
                  std::uint32_t index);
  // A TrialControl of `trial`: its purpose ("learning", "adjoint") and learning iteration.
  void trialControl(std::uint32_t plant_id, std::int32_t trial, const std::string& purpose,
                    std::int32_t learning_iteration);
  // theta_a_encoder: t = 0 .. N. A record of another size than the reference is counted but
  // gives no error.
  void plantTrial(std::uint32_t plant_id, std::int32_t trial, bool completed,
                  std::uint32_t missed_commands, const Eigen::VectorXd& theta_a_encoder, double t);
  void estimateTrial(std::uint32_t plant_id, std::int32_t trial, const Eigen::VectorXd& theta_a_hat,
                     double t);
  void ilcInput(std::uint32_t plant_id, std::int32_t iteration, double t);
  void status(const ServiceView& s, double t);

  // The view at time `now` [s] (>= every event time). Never throws but std::bad_alloc.
  Snapshot snapshot(double now) const;

 private:
  struct Endpoint {
    std::string participant;
    std::string topic;
    std::string type;
    bool writer = false;
  };
  struct TrialRecord {
    IterationView view;
    std::optional<double> plant_trial_t;
    std::optional<double> estimate_trial_t;
  };

  TrialRecord& record(std::int32_t trial);
  void trimLatency(double now);

  Eigen::VectorXd reference_;
  std::uint32_t plant_id_;
  int domain_id_;
  double rate_window_s_;
  std::optional<double> start_t_;
  std::map<std::string, ParticipantInfo> participants_;
  std::map<std::string, Endpoint> endpoints_;
  std::map<std::string, std::string> topic_types_;
  std::map<std::string, std::deque<double>> arrivals_;  // topic -> receipt times in the window
  std::map<std::string, std::uint64_t> counts_;
  std::optional<PlantView> plant_;
  std::map<std::int32_t, TrialRecord> trials_;
  std::optional<double> trial0_error_;
  std::optional<double> last_update_ms_;
  // Loop latency: sensor receipt per (trial, index); latencies with the time they were taken.
  std::map<std::pair<std::int32_t, std::uint32_t>, double> sensor_t_;
  std::deque<std::pair<double, double>> latencies_;  // (t, latency s)
  std::deque<double> sensor_arrivals_;
  std::uint64_t missed_total_ = 0;
  std::map<std::pair<std::string, std::uint32_t>, std::pair<ServiceView, double>> services_;
};

// The JSON form of a snapshot (the contract of `flexarm-monitor --json`):
//   {"elapsed_s", "domain_id", "participants": [{"name","guid","host","process","addresses"}],
//    "hosts": {label: [names]}, "topics": [{"name","type","writers","readers","samples",
//    "rate_hz"}], "statistics_topics", "plant": {"plant_id","trial","phase","index","purpose",
//    "learning_iteration"} | null, "iterations": [{"iteration" (the trial's number),
//    "max_error_encoder","max_error_estimate","ratio","missed_commands","learner_update_ms",
//    "completed","purpose","learning_iteration"}], "loop": {"samples","answered",
//    "latency_p50_us","latency_p99_us","latency_max_us","missed_commands"},
//    "last_learner_update_ms", "services": [{"role","plant_id","ready_trial","messages_in",
//    "messages_out","messages_rejected","last_error","age_s"}]}
// Absent values are null.
nlohmann::json toJson(const Snapshot& s);

// The terminal view: a few aligned sections, no control characters. `width` >= 40.
std::string formatView(const Snapshot& s, int width = 100);

// The label a participant's host is shown under: the host name and, in brackets, its
// addresses ("rig-pc [10.0.0.5]"); "unknown host" when it announced neither.
std::string hostLabel(const ParticipantInfo& p);

}  // namespace flexarm::monitor
