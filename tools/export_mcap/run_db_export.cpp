#include "export_mcap/run_db_export.hpp"

#include <sqlite3.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <tuple>
#include <utility>
#include <variant>
#include <vector>

#include "config/experiment_config.hpp"
#include "dds/topics.hpp"
#include "flexarm_idl/names.hpp"
#include "recorder/mcap_recording.hpp"
#include "recorder_db/sqlite_statement.hpp"

namespace flexarm::tools {
namespace {

using recorder_db::Statement;
using AttemptKey = std::tuple<std::uint32_t, std::int32_t, std::uint32_t>;  // plant, trial, attempt
using SampleKey = std::tuple<std::uint32_t, std::int32_t, std::uint32_t, std::uint32_t>;

using Sample = std::variant<ilc::SensorSample, ilc::ActuatorCommand, ilc::ArmAngleEstimate,
                            ilc::IlcInput, ilc::PlantTrial, ilc::EstimateTrial, ilc::CommandTrial,
                            ilc::TrialControl, ilc::TrialState, ilc::ServiceStatus>;

// The topic of each type, in Sample's order (also the order of equal times).
constexpr std::array<std::string_view, std::variant_size_v<Sample>> kTopics = {
    dds::topic::kSensor,       dds::topic::kCommand,      dds::topic::kArmEstimate,
    dds::topic::kIlcInput,     dds::topic::kPlantTrial,   dds::topic::kEstimateTrial,
    dds::topic::kCommandTrial, dds::topic::kTrialControl, dds::topic::kTrialState,
    dds::topic::kStatus};

struct Message {
  std::uint64_t time = 0;
  std::size_t order = 0;  // reading order: ties keep it
  Sample sample;
};

class ReadOnlyDb {
 public:
  explicit ReadOnlyDb(std::string path) : path_(std::move(path)) {
    if (sqlite3_open_v2(path_.c_str(), &db_, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
      const std::string msg = db_ != nullptr ? sqlite3_errmsg(db_) : "out of memory";
      sqlite3_close(db_);
      throw std::runtime_error(path_ + ": cannot open the run database read-only: " + msg);
    }
  }
  ~ReadOnlyDb() { sqlite3_close(db_); }
  ReadOnlyDb(const ReadOnlyDb&) = delete;
  ReadOnlyDb& operator=(const ReadOnlyDb&) = delete;

  Statement query(const char* sql) { return Statement(db_, path_, sql); }
  const std::string& path() const { return path_; }

  std::string meta(const char* key) {
    Statement st(db_, path_, "SELECT value FROM meta WHERE key = ?");
    st.bind(1, std::string_view(key));
    std::string value;
    if (st.next()) value = st.text(0);
    while (st.next()) {
    }
    return value;
  }

 private:
  std::string path_;
  sqlite3* db_ = nullptr;
};

[[noreturn]] void badValue(const ReadOnlyDb& db, const char* table, const char* column,
                           const std::string& value, const char* expected) {
  throw std::runtime_error(db.path() + ": " + table + "." + column + " is '" + value +
                           "', expected " + expected);
}

// The IDL enumerator whose name (idl/names.hpp) is `text`.
template <class E, std::size_t N>
E enumNamed(const ReadOnlyDb& db, const char* table, const char* column, const std::string& text,
            const std::array<E, N>& all) {
  for (E e : all)
    if (text == ilc::name(e)) return e;
  std::string names;
  for (E e : all) names += std::string(names.empty() ? "" : ", ") + ilc::name(e);
  badValue(db, table, column, text, ("one of " + names).c_str());
}

constexpr std::array kCommands = {ilc::TRIAL_START, ilc::TRIAL_STOP, ilc::TRIAL_ABORT,
                                  ilc::TRIAL_RESET, ilc::EXPERIMENT_DONE};
constexpr std::array kPhases = {ilc::PHASE_IDLE,    ilc::PHASE_RESETTING, ilc::PHASE_READY,
                                ilc::PHASE_RUNNING, ilc::PHASE_COMPLETED, ilc::PHASE_ABORTED};
constexpr std::array kRoles = {ilc::ROLE_PLANT,     ilc::ROLE_ESTIMATOR, ilc::ROLE_CONTROLLER,
                               ilc::ROLE_LEARNER,   ilc::ROLE_RECORDER,  ilc::ROLE_SUPERVISOR,
                               ilc::ROLE_IDENTIFIER};
constexpr std::array kOutcomes = {ilc::TRIAL_COMPLETED, ilc::TRIAL_ABORTED};
constexpr std::array kPurposes = {ilc::TRIAL_LEARNING, ilc::TRIAL_ADJOINT};

// A trial record's plant, trial and attempt.
template <class Record>
void setAttempt(Record& r, const AttemptKey& key) {
  r.plant_id(std::get<0>(key));
  r.trial(std::get<1>(key));
  r.attempt(std::get<2>(key));
}

// "3,17,42" -> {3, 17, 42}; "" -> {}.
std::vector<std::uint32_t> indices(const ReadOnlyDb& db, const std::string& text) {
  std::vector<std::uint32_t> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    std::size_t used = 0;
    unsigned long v = 0;
    try {
      v = std::stoul(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || v > 0xffffffffUL)
      badValue(db, "estimate_trial", "missing_indices", text, "comma-separated sample indices");
    out.push_back(static_cast<std::uint32_t>(v));
  }
  return out;
}

struct Reader {
  Reader(ReadOnlyDb& d, int schema_version, double T)
      : db(d), schema(schema_version), sample_time(T) {}

  ReadOnlyDb& db;
  int schema = 0;
  double sample_time = 0.0;
  std::vector<Message> out;

  void add(std::uint64_t time, Sample s) { out.push_back({time, out.size(), std::move(s)}); }

  // Sensor rows by attempt (index order), kept for the records; their stamps by sample.
  std::map<AttemptKey, std::vector<ilc::SensorSample>> sensors;
  std::map<SampleKey, std::uint64_t> sensor_stamp;
  std::map<AttemptKey, std::pair<std::uint64_t, std::uint64_t>> trial_times;  // start, end
  std::map<AttemptKey, std::vector<ilc::ActuatorCommand>> commands;
  // (plant, trial) -> first control stamp, purpose, iteration.
  struct TrialInfo {
    std::uint64_t first_control = 0;
    ilc::TrialPurpose purpose = ilc::TRIAL_LEARNING;
    std::int32_t iteration = 0;
    bool known = false;
  };
  std::map<std::pair<std::uint32_t, std::int32_t>, TrialInfo> trials;

  void readPlantTrialTimes() {
    Statement st = db.query("SELECT plant_id, trial, attempt, start_ns, end_ns FROM plant_trial");
    while (st.next()) trial_times[{st.u32(0), st.i32(1), st.u32(2)}] = {st.u64(3), st.u64(4)};
  }

  void readSensor() {
    Statement st = db.query(
        "SELECT plant_id, trial, attempt, idx, stamp_ns, theta_m, arm_acc, theta_a_encoder "
        "FROM sensor ORDER BY plant_id, trial, attempt, idx");
    while (st.next()) {
      ilc::SensorSample s;
      s.plant_id(st.u32(0));
      s.trial(st.i32(1));
      s.attempt(st.u32(2));
      s.index(st.u32(3));
      s.stamp_ns(st.u64(4));
      s.theta_m(st.real(5));
      s.arm_acc(st.real(6));
      s.theta_a_encoder(st.real(7));
      std::uint64_t time = s.stamp_ns();
      if (time == 0) {  // filled from the PlantTrial record: its nominal sampling time
        const auto it = trial_times.find({s.plant_id(), s.trial(), s.attempt()});
        if (it != trial_times.end())
          time = it->second.first +
                 static_cast<std::uint64_t>(std::llround(s.index() * sample_time * 1e9));
      }
      sensor_stamp[{s.plant_id(), s.trial(), s.attempt(), s.index()}] = time;
      sensors[{s.plant_id(), s.trial(), s.attempt()}].push_back(s);
      add(time, s);
    }
  }

  void readCommand() {
    Statement st = db.query(
        "SELECT plant_id, trial, attempt, idx, sensor_stamp_ns, u_fb, u_ilc, u FROM command "
        "ORDER BY plant_id, trial, attempt, idx");
    while (st.next()) {
      ilc::ActuatorCommand c;
      c.plant_id(st.u32(0));
      c.trial(st.i32(1));
      c.attempt(st.u32(2));
      c.index(st.u32(3));
      c.sensor_stamp_ns(st.u64(4));
      c.u_fb(st.real(5));
      c.u_ilc(st.real(6));
      c.u(st.real(7));
      commands[{c.plant_id(), c.trial(), c.attempt()}].push_back(c);
      add(c.sensor_stamp_ns() != 0 ? c.sensor_stamp_ns()
                                   : stampOf(c.plant_id(), c.trial(), c.attempt(), c.index()),
          c);
    }
  }

  std::uint64_t stampOf(std::uint32_t plant, std::int32_t trial, std::uint32_t attempt,
                        std::uint32_t idx) const {
    const auto it = sensor_stamp.find({plant, trial, attempt, idx});
    return it == sensor_stamp.end() ? 0 : it->second;
  }

  std::uint64_t endOf(const AttemptKey& key) const {
    const auto it = trial_times.find(key);
    return it == trial_times.end() ? 0 : it->second.second;
  }

  void readEstimate() {
    Statement st = db.query(
        "SELECT plant_id, trial, attempt, idx, theta_a_hat FROM estimate "
        "ORDER BY plant_id, trial, attempt, idx");
    while (st.next()) {
      ilc::ArmAngleEstimate e;
      e.plant_id(st.u32(0));
      e.trial(st.i32(1));
      e.attempt(st.u32(2));
      e.index(st.u32(3));
      e.theta_a_hat(st.real(4));
      add(stampOf(e.plant_id(), e.trial(), e.attempt(), e.index()), e);
    }
  }

  void readControl() {
    const char* sql = schema >= 3 ? "SELECT stamp_ns, plant_id, trial, attempt, command, samples, "
                                    "purpose, iteration FROM control ORDER BY stamp_ns"
                                  : "SELECT stamp_ns, plant_id, trial, attempt, command, samples, "
                                    "'learning', trial FROM control ORDER BY stamp_ns";
    Statement st = db.query(sql);
    while (st.next()) {
      ilc::TrialControl c;
      c.plant_id(st.u32(1));
      c.trial(st.i32(2));
      c.attempt(st.u32(3));
      c.command(enumNamed(db, "control", "command", st.text(4), kCommands));
      c.samples(st.u32(5));
      c.purpose(enumNamed(db, "control", "purpose", st.text(6), kPurposes));
      c.iteration(st.i32(7));
      TrialInfo& info = trials[{c.plant_id(), c.trial()}];
      if (!info.known || st.u64(0) < info.first_control) info.first_control = st.u64(0);
      if (c.command() == ilc::TRIAL_START || c.command() == ilc::TRIAL_RESET) {
        info.purpose = c.purpose();
        info.iteration = c.iteration();
      } else if (!info.known) {
        info.purpose = c.purpose();
        info.iteration = c.iteration();
      }
      info.known = true;
      add(st.u64(0), c);
    }
  }

  void readIlcInput() {
    Statement st = db.query(
        "SELECT plant_id, iteration, idx, u FROM ilc_input ORDER BY plant_id, iteration, idx");
    std::map<std::pair<std::uint32_t, std::int32_t>, std::vector<double>> inputs;
    while (st.next()) {
      std::vector<double>& u = inputs[{st.u32(0), st.i32(1)}];
      if (st.u32(2) != u.size())
        badValue(db, "ilc_input", "idx", std::to_string(st.u32(2)),
                 ("the next index " + std::to_string(u.size()) + " of iteration " +
                  std::to_string(st.i32(1)))
                     .c_str());
      u.push_back(st.real(3));
    }
    for (auto& [key, u] : inputs) {
      ilc::IlcInput in;
      in.plant_id(key.first);
      in.iteration(key.second);
      in.sample_time(sample_time);
      in.u(std::move(u));
      const auto it = trials.find(key);
      const bool known = it != trials.end() && it->second.known;
      in.purpose(known ? it->second.purpose : ilc::TRIAL_LEARNING);
      in.learning_iteration(known ? it->second.iteration : key.second);
      add(known ? it->second.first_control : 0, std::move(in));
    }
  }

  void readPlantTrial() {
    Statement st = db.query(
        "SELECT plant_id, trial, attempt, outcome, start_ns, end_ns, missed_commands, reason, "
        "samples FROM plant_trial ORDER BY plant_id, trial, attempt");
    Statement applied = db.query(
        "SELECT idx, u FROM applied_input WHERE plant_id = ? AND trial = ? AND attempt = ? "
        "ORDER BY idx");
    while (st.next()) {
      ilc::PlantTrial p;
      const AttemptKey key{st.u32(0), st.i32(1), st.u32(2)};
      setAttempt(p, key);
      p.outcome(enumNamed(db, "plant_trial", "outcome", st.text(3), kOutcomes));
      p.start_ns(st.u64(4));
      p.end_ns(st.u64(5));
      p.missed_commands(st.u32(6));
      p.reason(st.text(7));
      const std::uint32_t samples = st.u32(8);
      std::vector<double> theta_m, arm_acc, theta_a;
      for (const ilc::SensorSample& s : sensors[key]) {
        if (s.index() >= samples) break;
        theta_m.push_back(s.theta_m());
        arm_acc.push_back(s.arm_acc());
        theta_a.push_back(s.theta_a_encoder());
      }
      p.theta_m(std::move(theta_m));
      p.arm_acc(std::move(arm_acc));
      p.theta_a_encoder(std::move(theta_a));
      applied.bindAll(p.plant_id(), p.trial(), p.attempt());
      std::vector<double> u;
      while (applied.next()) u.push_back(applied.real(1));
      p.u(std::move(u));
      add(p.end_ns(), std::move(p));
    }
  }

  void readEstimateTrial() {
    Statement st = db.query(
        "SELECT plant_id, trial, attempt, estimator, missing_indices FROM estimate_trial "
        "ORDER BY plant_id, trial, attempt");
    Statement values = db.query(
        "SELECT theta_a_hat FROM trial_estimate WHERE plant_id = ? AND trial = ? AND attempt = ? "
        "ORDER BY idx");
    while (st.next()) {
      ilc::EstimateTrial e;
      const AttemptKey key{st.u32(0), st.i32(1), st.u32(2)};
      setAttempt(e, key);
      e.estimator(st.text(3));
      e.missing(indices(db, st.text(4)));
      values.bindAll(e.plant_id(), e.trial(), e.attempt());
      std::vector<double> theta;
      while (values.next()) theta.push_back(values.real(0));
      e.theta_a_hat(std::move(theta));
      add(endOf(key), std::move(e));
    }
  }

  void readCommandTrial() {
    Statement st = db.query(
        "SELECT plant_id, trial, attempt, samples FROM command_trial ORDER BY plant_id, trial, "
        "attempt");
    while (st.next()) {
      ilc::CommandTrial c;
      const AttemptKey key{st.u32(0), st.i32(1), st.u32(2)};
      setAttempt(c, key);
      const std::uint32_t samples = st.u32(3);
      std::vector<std::uint64_t> stamps(samples, 0);
      std::vector<double> u_fb(samples, std::nan("")), u_ilc(samples, std::nan("")),
          u(samples, std::nan(""));
      for (const ilc::ActuatorCommand& a : commands[key]) {
        if (a.index() >= samples) continue;
        stamps[a.index()] = a.sensor_stamp_ns();
        u_fb[a.index()] = a.u_fb();
        u_ilc[a.index()] = a.u_ilc();
        u[a.index()] = a.u();
      }
      c.sensor_stamp_ns(std::move(stamps));
      c.u_fb(std::move(u_fb));
      c.u_ilc(std::move(u_ilc));
      c.u(std::move(u));
      add(endOf(key), std::move(c));
    }
  }

  void readTrialState() {
    Statement st = db.query(
        "SELECT stamp_ns, plant_id, trial, attempt, phase, idx FROM trial_state ORDER BY stamp_ns");
    while (st.next()) {
      ilc::TrialState s;
      s.plant_id(st.u32(1));
      s.trial(st.i32(2));
      s.attempt(st.u32(3));
      s.phase(enumNamed(db, "trial_state", "phase", st.text(4), kPhases));
      s.index(st.u32(5));
      add(st.u64(0), s);
    }
  }

  void readStatus() {
    Statement st = db.query(
        "SELECT stamp_ns, role, plant_id, ready_trial, messages_in, messages_rejected, "
        "messages_out, last_error FROM status ORDER BY stamp_ns");
    while (st.next()) {
      ilc::ServiceStatus s;
      s.stamp_ns(st.u64(0));
      s.role(enumNamed(db, "status", "role", st.text(1), kRoles));
      s.plant_id(st.u32(2));
      s.ready_trial(st.i32(3));
      s.messages_in(st.u64(4));
      s.messages_rejected(st.u64(5));
      s.messages_out(st.u64(6));
      s.last_error(st.text(7));
      add(s.stamp_ns(), s);
    }
  }
};

}  // namespace

McapExportResult exportRunDbToMcap(const std::string& db_path, const std::string& mcap_path,
                                   recorder::McapOptions options) {
  ReadOnlyDb db(db_path);
  McapExportResult result;
  const std::string version = db.meta("schema_version");
  if (version != "2" && version != "3") badValue(db, "meta", "schema_version", version, "2 or 3");
  result.schema_version = version == "2" ? 2 : 3;

  double sample_time = 0.0;
  try {
    sample_time = parseExperimentConfig(db.meta("config")).sample_time;
  } catch (const std::exception& e) {
    throw std::runtime_error(db_path + ": meta config (the run's configuration): " + e.what());
  }

  Reader r(db, result.schema_version, sample_time);
  r.readPlantTrialTimes();
  r.readSensor();
  r.readCommand();
  r.readEstimate();
  r.readControl();
  r.readIlcInput();
  r.readPlantTrial();
  r.readEstimateTrial();
  r.readCommandTrial();
  r.readTrialState();
  r.readStatus();
  std::stable_sort(r.out.begin(), r.out.end(), [](const Message& a, const Message& b) {
    return std::make_tuple(a.time, a.sample.index(), a.order) <
           std::make_tuple(b.time, b.sample.index(), b.order);
  });

  options.library = "flexarm-export-mcap";
  options.sync_chunks = false;
  recorder::McapRecording mcap(mcap_path, options);
  for (const Message& m : r.out) {
    const std::string_view topic = kTopics[m.sample.index()];
    std::visit([&](const auto& s) { mcap.write(topic, s, m.time, m.time); }, m.sample);
    ++result.topic[std::string(topic)];
  }
  mcap.close();
  if (mcap.failed()) throw std::runtime_error(mcap_path + ": " + mcap.error());
  if (mcap.skippedCount() != 0)
    throw std::runtime_error(mcap_path + ": " + std::to_string(mcap.skippedCount()) +
                             " samples could not be serialized");
  result.messages = mcap.messageCount();
  result.chunks = mcap.chunkCount();
  return result;
}

}  // namespace flexarm::tools
