#include "monitor/monitor_state.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "ilc/trial_metrics.hpp"

namespace flexarm::monitor {
namespace {

// The q-quantile (0 <= q <= 1) of `v` by the nearest-rank rule; v non-empty.
double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::min(v.size() - 1, rank == 0 ? 0 : rank - 1)];
}

template <class T>
nlohmann::json opt(const std::optional<T>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

template <class T>
std::string optFmt(const char* format, const std::optional<T>& v) {
  return v ? fmt(format, static_cast<double>(*v)) : std::string("-");
}

std::string pad(std::string s, std::size_t n) {
  if (s.size() < n) s.append(n - s.size(), ' ');
  return s;
}

}  // namespace

std::string hostLabel(const ParticipantInfo& p) {
  std::string addresses;
  for (const std::string& a : p.addresses) addresses += (addresses.empty() ? "" : ", ") + a;
  if (p.host.empty() && addresses.empty()) return "unknown host";
  if (addresses.empty()) return p.host;
  if (p.host.empty()) return "[" + addresses + "]";
  return p.host + " [" + addresses + "]";
}

MonitorState::MonitorState(Eigen::VectorXd reference, std::uint32_t plant_id, int domain_id,
                           double rate_window_s)
    : reference_(std::move(reference)),
      plant_id_(plant_id),
      domain_id_(domain_id),
      rate_window_s_(rate_window_s) {
  if (reference_.size() < 2) {
    throw std::invalid_argument("monitor: the reference has " + std::to_string(reference_.size()) +
                                " samples, at least 2 needed");
  }
  if (!(rate_window_s_ > 0.0)) {
    throw std::invalid_argument("monitor: rate window " + std::to_string(rate_window_s_) +
                                " s is not positive");
  }
}

void MonitorState::participantDiscovered(const ParticipantInfo& p) { participants_[p.guid] = p; }

void MonitorState::participantRemoved(const std::string& guid) {
  participants_.erase(guid);
  for (auto it = endpoints_.begin(); it != endpoints_.end();) {
    it = it->second.participant == guid ? endpoints_.erase(it) : std::next(it);
  }
}

void MonitorState::endpointDiscovered(const std::string& endpoint_guid,
                                      const std::string& participant_guid, const std::string& topic,
                                      const std::string& type, bool writer) {
  endpoints_[endpoint_guid] = Endpoint{participant_guid, topic, type, writer};
  topic_types_.emplace(topic, type);
}

void MonitorState::endpointRemoved(const std::string& endpoint_guid) {
  endpoints_.erase(endpoint_guid);
}

void MonitorState::sampleRead(const std::string& topic, double t) {
  if (!start_t_) start_t_ = t;
  ++counts_[topic];
  auto& q = arrivals_[topic];
  q.push_back(t);
  while (!q.empty() && q.front() < t - rate_window_s_) q.pop_front();
}

MonitorState::TrialRecord& MonitorState::record(std::int32_t trial) {
  const bool fresh = trials_.count(trial) == 0;
  TrialRecord& r = trials_[trial];
  r.view.iteration = trial;
  if (fresh) r.view.learning_iteration = trial;
  return r;
}

void MonitorState::sensor(std::uint32_t plant_id, std::int32_t trial, std::uint32_t index,
                          double t) {
  if (plant_id != plant_id_) return;
  sensor_t_[{trial, index}] = t;
  sensor_arrivals_.push_back(t);
  if (!plant_ || plant_->trial <= trial) {
    if (!plant_) plant_ = PlantView{plant_id, trial, "running", index};
    plant_->trial = trial;
    plant_->index = index;
  }
  trimLatency(t);
}

void MonitorState::command(std::uint32_t plant_id, std::int32_t trial, std::uint32_t index,
                           double t) {
  if (plant_id != plant_id_) return;
  const auto it = sensor_t_.find({trial, index});
  if (it == sensor_t_.end()) return;
  latencies_.emplace_back(t, std::max(0.0, t - it->second));
  sensor_t_.erase(it);
  trimLatency(t);
}

void MonitorState::trimLatency(double now) {
  const double horizon = now - rate_window_s_;
  while (!latencies_.empty() && latencies_.front().first < horizon) latencies_.pop_front();
  while (!sensor_arrivals_.empty() && sensor_arrivals_.front() < horizon) {
    sensor_arrivals_.pop_front();
  }
  for (auto it = sensor_t_.begin(); it != sensor_t_.end();) {
    it = it->second < horizon ? sensor_t_.erase(it) : std::next(it);
  }
}

void MonitorState::trialState(std::uint32_t plant_id, std::int32_t trial, const std::string& phase,
                              std::uint32_t index) {
  if (plant_id != plant_id_) return;
  plant_ = PlantView{plant_id, trial, phase, index};
}

void MonitorState::trialControl(std::uint32_t plant_id, std::int32_t trial,
                                const std::string& purpose, std::int32_t learning_iteration) {
  if (plant_id != plant_id_ || trial < 0) return;
  TrialRecord& r = record(trial);
  r.view.purpose = purpose;
  r.view.learning_iteration = learning_iteration;
}

void MonitorState::plantTrial(std::uint32_t plant_id, std::int32_t trial, bool completed,
                              std::uint32_t missed_commands, const Eigen::VectorXd& theta_a_encoder,
                              double t) {
  if (plant_id != plant_id_) return;
  TrialRecord& r = record(trial);
  if (!r.view.missed_commands) missed_total_ += missed_commands;
  r.view.missed_commands = missed_commands;
  r.view.completed = completed;
  r.plant_trial_t = t;
  if (completed && theta_a_encoder.size() == reference_.size()) {
    const double e = trialErrors(reference_, theta_a_encoder).max_abs;
    r.view.max_error_encoder = e;
    if (trial == 0) trial0_error_ = e;
    if (trial0_error_ && *trial0_error_ > 0.0) r.view.ratio = e / *trial0_error_;
  }
}

void MonitorState::estimateTrial(std::uint32_t plant_id, std::int32_t trial,
                                 const Eigen::VectorXd& theta_a_hat, double t) {
  if (plant_id != plant_id_) return;
  TrialRecord& r = record(trial);
  r.estimate_trial_t = t;
  if (theta_a_hat.size() == reference_.size()) {
    r.view.max_error_estimate = trialErrors(reference_, theta_a_hat).max_abs;
  }
}

void MonitorState::ilcInput(std::uint32_t plant_id, std::int32_t iteration, double t) {
  if (plant_id != plant_id_ || iteration < 1) return;
  const auto it = trials_.find(iteration - 1);
  if (it == trials_.end() || !it->second.plant_trial_t || !it->second.estimate_trial_t) return;
  const double ms = 1e3 * (t - std::max(*it->second.plant_trial_t, *it->second.estimate_trial_t));
  it->second.view.learner_update_ms = ms;
  last_update_ms_ = ms;
}

void MonitorState::status(const ServiceView& s, double t) {
  services_[{s.role, s.plant_id}] = {s, t};
}

Snapshot MonitorState::snapshot(double now) const {
  Snapshot s;
  s.domain_id = domain_id_;
  s.elapsed_s = start_t_ ? now - *start_t_ : 0.0;
  for (const auto& [guid, p] : participants_) s.participants.push_back(p);
  std::sort(s.participants.begin(), s.participants.end(),
            [](const ParticipantInfo& a, const ParticipantInfo& b) { return a.name < b.name; });
  for (const ParticipantInfo& p : s.participants) s.hosts[hostLabel(p)].push_back(p.name);

  std::map<std::string, TopicView> topics;
  auto topicView = [&](const std::string& name) -> TopicView& {
    TopicView& v = topics[name];
    v.name = name;
    if (const auto it = topic_types_.find(name); it != topic_types_.end()) v.type = it->second;
    return v;
  };
  std::set<std::string> statistics;
  for (const auto& [guid, e] : endpoints_) {
    if (e.topic.rfind("_fastdds_statistics_", 0) == 0) {
      statistics.insert(e.topic);
      continue;
    }
    TopicView& v = topicView(e.topic);
    (e.writer ? v.writers : v.readers) += 1;
  }
  for (const auto& [name, count] : counts_) {
    TopicView& v = topicView(name);
    v.samples = count;
    const auto& q = arrivals_.at(name);
    std::size_t recent = 0;
    for (double t : q) recent += t >= now - rate_window_s_ ? 1 : 0;
    v.rate_hz = static_cast<double>(recent) / rate_window_s_;
  }
  for (auto& [name, v] : topics) s.topics.push_back(v);
  s.statistics_topics = statistics.size();

  s.plant = plant_;
  if (s.plant) {
    const auto it = trials_.find(s.plant->trial);
    if (it != trials_.end()) {
      s.plant->purpose = it->second.view.purpose;
      s.plant->learning_iteration = it->second.view.learning_iteration;
    } else if (s.plant->trial >= 0) {
      s.plant->learning_iteration = s.plant->trial;
    }
  }
  for (const auto& [trial, r] : trials_) s.iterations.push_back(r.view);

  std::vector<double> window;
  for (const auto& [t, latency] : latencies_) {
    if (t >= now - rate_window_s_) window.push_back(latency * 1e6);
  }
  std::uint64_t sensors = 0;
  for (double t : sensor_arrivals_) sensors += t >= now - rate_window_s_ ? 1 : 0;
  s.loop.samples = sensors;
  s.loop.answered = window.size();
  if (!window.empty()) {
    s.loop.latency_p50_us = quantile(window, 0.50);
    s.loop.latency_p99_us = quantile(window, 0.99);
    s.loop.latency_max_us = *std::max_element(window.begin(), window.end());
  }
  s.loop.missed_commands = missed_total_;
  s.last_learner_update_ms = last_update_ms_;
  for (const auto& [key, entry] : services_) {
    ServiceView v = entry.first;
    v.age_s = now - entry.second;
    s.services.push_back(v);
  }
  return s;
}

nlohmann::json toJson(const Snapshot& s) {
  nlohmann::json j;
  j["elapsed_s"] = s.elapsed_s;
  j["domain_id"] = s.domain_id;
  j["participants"] = nlohmann::json::array();
  for (const ParticipantInfo& p : s.participants) {
    j["participants"].push_back({{"name", p.name},
                                 {"guid", p.guid},
                                 {"host", p.host},
                                 {"process", p.process},
                                 {"addresses", p.addresses}});
  }
  j["hosts"] = nlohmann::json::object();
  for (const auto& [label, names] : s.hosts) j["hosts"][label] = names;
  j["topics"] = nlohmann::json::array();
  for (const TopicView& t : s.topics) {
    j["topics"].push_back({{"name", t.name},
                           {"type", t.type},
                           {"writers", t.writers},
                           {"readers", t.readers},
                           {"samples", t.samples},
                           {"rate_hz", t.rate_hz}});
  }
  j["statistics_topics"] = s.statistics_topics;
  j["plant"] = s.plant ? nlohmann::json{{"plant_id", s.plant->plant_id},
                                        {"trial", s.plant->trial},
                                        {"phase", s.plant->phase},
                                        {"index", s.plant->index},
                                        {"purpose", s.plant->purpose},
                                        {"learning_iteration", s.plant->learning_iteration}}
                       : nlohmann::json(nullptr);
  j["iterations"] = nlohmann::json::array();
  for (const IterationView& i : s.iterations) {
    j["iterations"].push_back({{"iteration", i.iteration},
                               {"max_error_encoder", opt(i.max_error_encoder)},
                               {"max_error_estimate", opt(i.max_error_estimate)},
                               {"ratio", opt(i.ratio)},
                               {"missed_commands", opt(i.missed_commands)},
                               {"learner_update_ms", opt(i.learner_update_ms)},
                               {"completed", i.completed},
                               {"purpose", i.purpose},
                               {"learning_iteration", i.learning_iteration}});
  }
  j["loop"] = {{"samples", s.loop.samples},
               {"answered", s.loop.answered},
               {"latency_p50_us", opt(s.loop.latency_p50_us)},
               {"latency_p99_us", opt(s.loop.latency_p99_us)},
               {"latency_max_us", opt(s.loop.latency_max_us)},
               {"missed_commands", s.loop.missed_commands}};
  j["last_learner_update_ms"] = opt(s.last_learner_update_ms);
  j["services"] = nlohmann::json::array();
  for (const ServiceView& v : s.services) {
    j["services"].push_back({{"role", v.role},
                             {"plant_id", v.plant_id},
                             {"ready_trial", v.ready_trial},
                             {"messages_in", v.messages_in},
                             {"messages_out", v.messages_out},
                             {"messages_rejected", v.messages_rejected},
                             {"last_error", v.last_error},
                             {"age_s", v.age_s}});
  }
  return j;
}

std::string formatView(const Snapshot& s, int width) {
  const auto w = static_cast<std::size_t>(std::max(40, width));
  std::ostringstream out;
  auto rule = [&](const std::string& title) {
    std::string line = "-- " + title + " ";
    if (line.size() < w) line.append(w - line.size(), '-');
    out << line << "\n";
  };
  out << "flexarm-monitor  domain " << s.domain_id << "  " << fmt("%.1f", s.elapsed_s) << " s\n";

  rule("hosts and participants (" + std::to_string(s.participants.size()) + ")");
  for (const auto& [label, names] : s.hosts) {
    std::string list;
    for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
    out << "  " << label << ": " << list << "\n";
  }

  rule("topics");
  out << "  " << pad("topic", 26) << pad("type", 24) << pad("writers", 9) << pad("readers", 9)
      << pad("samples", 10) << "rate [Hz]\n";
  for (const TopicView& t : s.topics) {
    out << "  " << pad(t.name, 26) << pad(t.type, 24) << pad(std::to_string(t.writers), 9)
        << pad(std::to_string(t.readers), 9) << pad(std::to_string(t.samples), 10)
        << fmt("%.1f", t.rate_hz) << "\n";
  }
  if (s.statistics_topics > 0) {
    out << "  (+ " << s.statistics_topics << " Fast DDS statistics topics)\n";
  }

  rule("experiment");
  if (s.plant) {
    out << "  plant " << s.plant->plant_id << ": trial " << s.plant->trial
        << (s.plant->purpose == "adjoint" ? " (adjoint trial of iteration " +
                                                std::to_string(s.plant->learning_iteration) + ")"
                                          : "")
        << ", " << s.plant->phase << ", sample " << s.plant->index << "\n";
  } else {
    out << "  no plant seen yet\n";
  }
  out << "  " << pad("iteration", 11) << pad("max|e| enc [rad]", 18) << pad("max|e| est [rad]", 18)
      << pad("ratio", 10) << pad("missed", 8) << "learner update [ms]\n";
  const std::size_t first = s.iterations.size() > 12 ? s.iterations.size() - 12 : 0;
  for (std::size_t i = first; i < s.iterations.size(); ++i) {
    const IterationView& it = s.iterations[i];
    const std::string trial =
        std::to_string(it.iteration) +
        (it.purpose == "adjoint" ? " (adj " + std::to_string(it.learning_iteration) + ")" : "");
    out << "  " << pad(trial, 11) << pad(optFmt("%.4e", it.max_error_encoder), 18)
        << pad(optFmt("%.4e", it.max_error_estimate), 18)
        << pad(it.ratio ? fmt("%.2f %%", 100.0 * *it.ratio) : "-", 10)
        << pad(optFmt("%.0f", it.missed_commands), 8) << optFmt("%.2f", it.learner_update_ms)
        << "\n";
  }
  out << "  loop (sensor -> command at the monitor): " << s.loop.answered << " of "
      << s.loop.samples << " samples answered, p50 " << optFmt("%.0f", s.loop.latency_p50_us)
      << " us, p99 " << optFmt("%.0f", s.loop.latency_p99_us) << " us, max "
      << optFmt("%.0f", s.loop.latency_max_us) << " us; missed commands " << s.loop.missed_commands
      << "\n";
  out << "  last learner update: " << optFmt("%.2f", s.last_learner_update_ms) << " ms\n";

  rule("services");
  for (const ServiceView& v : s.services) {
    out << "  " << pad(v.role, 11) << "plant " << v.plant_id << "  ready for " << v.ready_trial
        << "  in " << v.messages_in << "  out " << v.messages_out << "  rejected "
        << v.messages_rejected << "  (" << fmt("%.1f", v.age_s) << " s ago)"
        << (v.last_error.empty() ? "" : "  last: " + v.last_error) << "\n";
  }
  return out.str();
}

}  // namespace flexarm::monitor
