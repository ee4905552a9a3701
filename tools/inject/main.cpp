// flexarm-inject: a stranger on the experiment's domain that publishes malformed messages on
// every topic while the experiment runs, to show that each service drops what is wrong and the
// experiment still reaches its normal result.
//
//   flexarm-inject [--config FILE] [--domain ID] [--profile XML] [--participant-profile NAME]
//                  [--plant-id ID] [--period MS] [--rounds R] [--timeout S] [--report FILE]
//
// It follows the run by reading the plant's sensor samples and commands, the trial records
// and the live estimates, and publishes rounds of bad messages (at most --rounds per trial,
// --period ms apart) built around the trial k and sample t it saw last. Rounds go out while
// the plant is between samples 5 and N/2 of a trial: then no real trial record, ILC input or
// trial control is on its way, so a keep-last-1 reader cannot lose a real sample to a bad one
// that arrived just after it (the readers take every sample as it arrives; this keeps the
// test about validation rather than about history depth). A round holds:
//   - values that are NaN or infinite (every channel of the loop types, trial vectors);
//   - vectors of the wrong length, and sequences as long as the IDL allows
//     (ilc::kMaxTrialSamples, far above N); one element more is refused by the writer itself,
//     which is counted as `refused_by_writer`;
//   - stale trial numbers (k - 2, or copies of the records of trial k - 1), trials that do not
//     exist (k + 1000, negative other than -1, the identification trial), indices beyond N;
//   - duplicated and out-of-order indices (exact copies of real samples of trial k);
//   - unknown plant ids, unknown enum values (outcome, command, phase, role);
//   - EstimateTrial.missing lists that are too long, beyond N or not increasing;
//   - CommandTrial stamps that do not increase, or that belong to no attempt the plant ran;
//   - attempt 0 (attempts start at 1), on copies of real messages that are also duplicates
//     or of an earlier trial, so that they are refused whether or not a service looks at
//     the attempt.
// A message it changes keeps the attempt of the live message it copies; one it builds from
// scratch carries the attempt under way (the latest sensor sample's; 1 before any).
// Every case meant to be malformed is first put to the protocol's record checks
// (services/protocol/record_checks.hpp), the ones the services apply: the first time a case
// goes out, the rejection they give is logged ("must be refused as field = value: why") and
// written to the report (`expected_rejections`); a case they accept is an error of the
// injector, logged and counted (`not_malformed`), and the injector then exits with status 1.
// The other cases (stale, unknown trial or plant, duplicates) are refused by where they stand
// in the experiment, not by their form.
// It never publishes a message that a service could take for a real one (a well-formed sample
// for an index still to come, a RESET or START of a trial the supervisor has not reached),
// which only access control can keep out (tools/lab secure-init). Trial numbers beyond the
// next trial are sent once trial 0 is under way, like every round (before that a late
// joiner's input U(k) is indistinguishable from one).
//
// It exits on EXPERIMENT_DONE for its plant (or on SIGINT/SIGTERM, or after --timeout s) and
// writes a JSON report: messages published per topic and case, and the rejection each
// malformed case must meet.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "dds/participant.hpp"
#include "dds/reader.hpp"
#include "dds/topics.hpp"
#include "dds/writer.hpp"
#include "flexarm_idl/flexarm.h"
#include "node/service_options.hpp"
#include "protocol/record_checks.hpp"
#include "protocol/trial_follower.hpp"

namespace flexarm {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::uint32_t kStranger = 4242;  // a plant id nobody serves
constexpr int kOversizedEvery = 25;        // rounds between the ~2 MB messages

template <class T>
dds::Writer<T> writer(dds::DdsParticipant& p, std::string_view topic) {
  return dds::Writer<T>(p, topic, dds::topic_spec(topic).writer_profile);
}

template <class T>
std::unique_ptr<dds::Reader<T>> reader(dds::DdsParticipant& p, std::string_view topic,
                                       std::string_view profile,
                                       const std::shared_ptr<dds::Notifier>& n) {
  return std::make_unique<dds::Reader<T>>(p, topic, profile, dds::ReaderMode::Queue, n);
}

class Injector {
 public:
  Injector(const node::ServiceOptions& o, std::chrono::milliseconds period, int per_trial)
      : per_trial_(per_trial),
        plant_(o.plant_id),
        n_(static_cast<std::uint32_t>(o.config.trialSamples())),
        T_(o.config.sample_time),
        u_max_(o.config.controller.u_max),
        period_(period),
        notifier_(std::make_shared<dds::Notifier>()),
        participant_(o.ddsOptions()),
        sensor_w_(writer<ilc::SensorSample>(participant_, dds::topic::kSensor)),
        command_w_(writer<ilc::ActuatorCommand>(participant_, dds::topic::kCommand)),
        estimate_w_(writer<ilc::ArmAngleEstimate>(participant_, dds::topic::kArmEstimate)),
        input_w_(writer<ilc::IlcInput>(participant_, dds::topic::kIlcInput)),
        plant_trial_w_(writer<ilc::PlantTrial>(participant_, dds::topic::kPlantTrial)),
        estimate_trial_w_(writer<ilc::EstimateTrial>(participant_, dds::topic::kEstimateTrial)),
        command_trial_w_(writer<ilc::CommandTrial>(participant_, dds::topic::kCommandTrial)),
        control_w_(writer<ilc::TrialControl>(participant_, dds::topic::kTrialControl)),
        state_w_(writer<ilc::TrialState>(participant_, dds::topic::kTrialState)),
        status_w_(writer<ilc::ServiceStatus>(participant_, dds::topic::kStatus)),
        sensor_r_(reader<ilc::SensorSample>(participant_, dds::topic::kSensor,
                                            dds::profile::kRecorderReader, notifier_)),
        command_r_(reader<ilc::ActuatorCommand>(participant_, dds::topic::kCommand,
                                                dds::profile::kRecorderReader, notifier_)),
        estimate_r_(reader<ilc::ArmAngleEstimate>(participant_, dds::topic::kArmEstimate,
                                                  dds::profile::kRecorderReader, notifier_)),
        plant_trial_r_(reader<ilc::PlantTrial>(participant_, dds::topic::kPlantTrial,
                                               dds::profile::kTrialReader, notifier_)),
        estimate_trial_r_(reader<ilc::EstimateTrial>(participant_, dds::topic::kEstimateTrial,
                                                     dds::profile::kTrialReader, notifier_)),
        control_r_(reader<ilc::TrialControl>(participant_, dds::topic::kTrialControl,
                                             dds::profile::kControlReader, notifier_)) {}

  int run(double timeout_s, const std::string& report_path) {
    const auto t0 = std::chrono::steady_clock::now();
    auto next = t0;
    bool done = false;
    while (!done && !node::stopRequested()) {
      done = follow();
      const auto now = std::chrono::steady_clock::now();
      if (std::chrono::duration<double>(now - t0).count() > timeout_s) {
        spdlog::warn("no EXPERIMENT_DONE after {} s: stopping", timeout_s);
        break;
      }
      if (!done && now >= next && inWindow()) {
        round();
        ++rounds_in_trial_;
        next = now + period_;
      }
      if (!done) notifier_->wait_for_change(notifier_->generation(), std::chrono::milliseconds(5));
    }
    nlohmann::json report;
    report["rounds"] = rounds_;
    report["trials_seen"] = trial_ + 1;
    report["refused_by_writer"] = refused_;
    std::uint64_t total = 0;
    for (const auto& [topic, cases] : sent_) {
      for (const auto& [name, count] : cases) {
        report["published"][topic][name] = count;
        total += count;
      }
    }
    report["published_total"] = total;
    report["expected_rejections"] = expected_;
    report["not_malformed"] = not_malformed_;
    spdlog::info("{} rounds, {} malformed messages published, {} refused by the writer", rounds_,
                 total, refused_);
    if (!report_path.empty()) std::ofstream(report_path) << report.dump(2) << "\n";
    if (not_malformed_ > 0) {
      spdlog::error("{} messages sent as malformed passed the protocol checks", not_malformed_);
      return 1;
    }
    return 0;
  }

 private:
  bool inWindow() const {
    if (trial_ < 0 || sensors_.empty() || rounds_in_trial_ >= per_trial_) return false;
    const std::uint32_t t = sensors_.back().index();
    return t >= 5 && t <= n_ / 2;
  }

  // The injector reads its own messages too: only what a real service could have published
  // counts (its bad messages all fail one of these checks; its copies are copies).
  bool realSensor(const ilc::SensorSample& s) const {
    if (s.plant_id() != plant_ || check(s)) return false;
    return trial_ < 0 ? s.trial() == 0 : (s.trial() == trial_ || s.trial() == trial_ + 1);
  }
  bool realRecord(const ilc::PlantTrial& t) const {
    return t.plant_id() == plant_ && t.outcome() == ilc::TRIAL_COMPLETED && t.trial() >= 0 &&
           t.trial() <= trial_ && !check(t);
  }
  bool realEstimate(const ilc::EstimateTrial& e) const {
    return e.plant_id() == plant_ && e.trial() >= 0 && e.trial() <= trial_ && !check(e);
  }
  // Of the attempt the sensor stream is at.
  template <class T>
  bool live(const T& m) const {
    return live_ && m.plant_id() == plant_ && m.trial() == live_->trial &&
           m.attempt() == live_->attempt;
  }
  // The attempt under way: the latest sensor sample's (1 before any).
  std::uint32_t liveAttempt() const { return live_ ? live_->attempt : 1; }

  // The protocol's checks, for N = the trial's N (every round is of a trial >= 0).
  std::optional<protocol::Rejection> check(const ilc::SensorSample& m) const {
    return protocol::checkSensorSample(m, n_);
  }
  std::optional<protocol::Rejection> check(const ilc::ActuatorCommand& m) const {
    return protocol::checkActuatorCommand(m, n_);
  }
  std::optional<protocol::Rejection> check(const ilc::ArmAngleEstimate& m) const {
    return protocol::checkArmAngleEstimate(m, n_);
  }
  std::optional<protocol::Rejection> check(const ilc::IlcInput& m) const {
    return protocol::checkIlcInput(m, n_, T_, u_max_);
  }
  std::optional<protocol::Rejection> check(const ilc::PlantTrial& m) const {
    return protocol::checkPlantTrial(m, n_);
  }
  std::optional<protocol::Rejection> check(const ilc::EstimateTrial& m) const {
    return protocol::checkEstimateTrial(m, n_);
  }
  std::optional<protocol::Rejection> check(const ilc::CommandTrial& m) const {
    return protocol::checkCommandTrial(m, n_);
  }
  std::optional<protocol::Rejection> check(const ilc::TrialControl& m) const {
    return protocol::checkTrialControl(m, n_);
  }
  std::optional<protocol::Rejection> check(const ilc::TrialState& m) const {
    return protocol::checkTrialState(m, n_);
  }

  // Takes what the real services published; true on EXPERIMENT_DONE for this plant.
  bool follow() {
    for (ilc::SensorSample& s : sensor_r_->drain()) {
      if (!realSensor(s)) continue;
      const protocol::AttemptId id{s.trial(), s.attempt()};
      if (live_ && id < *live_) continue;  // a late sample of an earlier attempt
      if (!live_ || id > *live_) {
        sensors_.clear();  // a new trial, or a repeat of this one
        commands_.clear();
        estimate_.reset();
        rounds_in_trial_ = 0;
        live_ = id;
        trial_ = s.trial();
      }
      if (sensors_.empty() || s.index() > sensors_.back().index()) sensors_.push_back(s);
      if (sensors_.size() > 8) sensors_.pop_front();
    }
    for (ilc::ActuatorCommand& c : command_r_->drain()) {
      if (!live(c) || check(c)) continue;
      if (commands_.empty() || c.index() > commands_.back().index()) commands_.push_back(c);
      if (commands_.size() > 8) commands_.pop_front();
    }
    for (ilc::ArmAngleEstimate& e : estimate_r_->drain()) {
      if (live(e) && !check(e)) estimate_ = e;
    }
    for (ilc::PlantTrial& t : plant_trial_r_->drain()) {
      if (realRecord(t)) plant_trial_ = t;
    }
    for (ilc::EstimateTrial& e : estimate_trial_r_->drain()) {
      if (realEstimate(e)) estimate_trial_ = e;
    }
    bool done = false;
    for (const ilc::TrialControl& c : control_r_->drain()) {
      if (c.plant_id() == plant_ && c.command() == ilc::EXPERIMENT_DONE) done = true;
    }
    return done;
  }

  // What a case is refused for: its form (the protocol checks), or where it stands (stale,
  // an unknown trial or plant, a duplicate).
  enum class Refused { kMalformed, kInContext };

  // Sends, as case `name`, a copy of `base` that `change(T&)` made wrong.
  template <class T, class F>
  void sendChanged(dds::Writer<T>& w, const char* topic, const char* name, const T& base,
                   F change, Refused refused) {
    T bad = base;
    change(bad);
    if (refused == Refused::kMalformed)
      sendMalformed(w, topic, name, bad);
    else
      send(w, topic, name, bad);
  }

  // Sends case `name`, which the protocol checks must refuse: the first time, the rejection
  // they give is logged and kept for the report; if they accept it, that is counted.
  template <class T>
  void sendMalformed(dds::Writer<T>& w, const char* topic, const char* name, const T& m) {
    const std::optional<protocol::Rejection> r = check(m);
    if (!r || r->topic != topic) {
      if (++not_malformed_ <= 10)
        spdlog::error("{} {}: sent as malformed, but the protocol checks {}", topic, name,
                      r ? "name the topic " + r->topic : std::string("accept it"));
    } else if (expected_[topic].emplace(name, r->text()).second) {
      spdlog::info("{} {}: must be refused as {}", topic, name, r->text());
    }
    send(w, topic, name, m);
  }

  template <class T>
  void send(dds::Writer<T>& w, const char* topic, const char* name, const T& m) {
    if (w.write(m)) {
      ++sent_[topic][name];
    } else {
      ++refused_;
    }
  }

  void round() {
    ++rounds_;
    const bool started = trial_ >= 0;
    const std::int32_t k = std::max<std::int32_t>(trial_, 0);
    const bool oversized = rounds_ % kOversizedEvery == 1;
    loopTopics(k, started);
    ilcInput(k, started, oversized);
    trialRecords(k, started, oversized);
    controlStateStatus(k, started);
  }

  // What every per-sample message can get wrong in its numbers: a stale trial (k - 2; trial
  // -1 is the identification trial, so a stale number is >= 0), a trial that does not exist
  // (k + 1000, once trial 0 is under way), an index beyond N, a plant nobody serves.
  template <class T>
  void wrongNumbers(dds::Writer<T>& w, const char* topic, const T& base, std::int32_t k,
                    bool started, std::uint32_t beyond_n) {
    T m = base;
    if (k >= 2) {
      m.trial(k - 2);
      send(w, topic, "stale_trial", m);
    }
    if (started) {
      m = base;
      m.trial(k + 1000);
      send(w, topic, "unknown_trial", m);
    }
    m = base;
    m.index(beyond_n);
    sendMalformed(w, topic, "index_beyond_N", m);
    m = base;
    m.plant_id(kStranger);
    send(w, topic, "unknown_plant", m);
  }

  void loopTopics(std::int32_t k, bool started) {
    const char* kS = "flexarm/sensor";
    ilc::SensorSample base;
    base.plant_id(plant_);
    base.trial(k);
    base.attempt(liveAttempt());
    if (!sensors_.empty()) base = sensors_.back();
    const std::uint32_t ahead = std::min(base.index() + 1, n_);
    const std::pair<const char*, int> channels[] = {{"theta_m_nan", 0}, {"arm_acc_inf", 1},
                                                    {"theta_a_encoder_-inf", 2}};
    for (const auto& [name, which] : channels) {
      ilc::SensorSample s = base;
      s.index(ahead);
      if (which == 0) s.theta_m(kNaN);
      if (which == 1) s.arm_acc(kInf);
      if (which == 2) s.theta_a_encoder(-kInf);
      sendMalformed(sensor_w_, kS, name, s);
    }
    if (!sensors_.empty()) {
      send(sensor_w_, kS, "duplicate", sensors_.back());
      if (sensors_.size() >= 4) send(sensor_w_, kS, "out_of_order", sensors_[sensors_.size() - 4]);
      ilc::SensorSample zero = sensors_.back();  // also a duplicate
      zero.attempt(0);
      sendMalformed(sensor_w_, kS, "attempt_zero", zero);
    }
    ilc::SensorSample s = base;
    s.trial(-7);
    send(sensor_w_, kS, "negative_trial", s);
    wrongNumbers(sensor_w_, kS, base, k, started, n_ + 7);

    const char* kC = "flexarm/command";
    ilc::ActuatorCommand c;
    c.plant_id(plant_);
    c.trial(k);
    c.attempt(base.attempt());
    c.index(base.index());
    c.u(0.0);
    c.u_fb(0.0);
    c.u_ilc(0.0);
    ilc::ActuatorCommand bad = c;
    bad.u(kNaN);
    sendMalformed(command_w_, kC, "u_nan", bad);
    bad = c;
    bad.u_fb(kInf);
    sendMalformed(command_w_, kC, "u_fb_inf", bad);
    bad = c;
    bad.u_ilc(-kInf);
    sendMalformed(command_w_, kC, "u_ilc_-inf", bad);
    if (!commands_.empty()) {
      send(command_w_, kC, "duplicate", commands_.back());
      if (commands_.size() >= 4)
        send(command_w_, kC, "out_of_order", commands_[commands_.size() - 4]);
      ilc::ActuatorCommand zero = commands_.back();  // also a duplicate
      zero.attempt(0);
      sendMalformed(command_w_, kC, "attempt_zero", zero);
    }
    wrongNumbers(command_w_, kC, c, k, started, n_ + 3);

    const char* kE = "flexarm/arm_estimate";
    ilc::ArmAngleEstimate e;
    e.plant_id(plant_);
    e.trial(k);
    e.attempt(base.attempt());
    e.index(ahead);
    e.theta_a_hat(kNaN);
    sendMalformed(estimate_w_, kE, "theta_a_hat_nan", e);
    if (estimate_) {
      send(estimate_w_, kE, "duplicate", *estimate_);
      ilc::ArmAngleEstimate zero = *estimate_;  // also a duplicate
      zero.attempt(0);
      sendMalformed(estimate_w_, kE, "attempt_zero", zero);
    }
    e.theta_a_hat(0.0);
    e.index(n_ + 1);
    sendMalformed(estimate_w_, kE, "index_beyond_N", e);
    e.index(0);
    e.trial(-3);
    send(estimate_w_, kE, "negative_trial", e);
    e.trial(k);
    e.plant_id(kStranger);
    send(estimate_w_, kE, "unknown_plant", e);
  }

  void ilcInput(std::int32_t k, bool started, bool oversized) {
    const char* kI = "flexarm/ilc_input";
    ilc::IlcInput in;
    in.plant_id(plant_);
    in.iteration(k + 1);
    in.sample_time(T_);
    std::vector<double> u(n_, 0.0);
    u[5] = kNaN;
    in.u(u);
    sendMalformed(input_w_, kI, "u_nan", in);
    u.assign(n_, 0.0);
    u[3] = 50.0;  // far beyond any u_max
    in.u(u);
    sendMalformed(input_w_, kI, "u_beyond_u_max", in);
    in.u(std::vector<double>(n_ - 1, 0.0));
    sendMalformed(input_w_, kI, "short", in);
    if (oversized) {
      in.u(std::vector<double>(ilc::kMaxTrialSamples, 0.0));
      sendMalformed(input_w_, kI, "oversized", in);
      in.u(std::vector<double>(ilc::kMaxTrialSamples + 1, 0.0));
      sendMalformed(input_w_, kI, "beyond_the_idl_bound", in);
    }
    in.u(std::vector<double>(n_, 0.0));
    in.sample_time(T_ * 31.0);
    sendMalformed(input_w_, kI, "wrong_sample_time", in);
    in.sample_time(T_);
    in.iteration(-2);
    sendMalformed(input_w_, kI, "negative_iteration", in);
    if (k >= 2) {
      in.iteration(k - 2);
      send(input_w_, kI, "stale_iteration", in);
    }
    if (started) {
      in.iteration(k + 1000);
      send(input_w_, kI, "unknown_iteration", in);
    }
    in.iteration(k + 1);
    in.plant_id(kStranger);
    send(input_w_, kI, "unknown_plant", in);
  }

  void trialRecords(std::int32_t k, bool started, bool oversized) {
    const char* kP = "flexarm/plant_trial";
    ilc::PlantTrial t;
    if (plant_trial_) {
      t = *plant_trial_;
    } else {
      t.plant_id(plant_);
      t.attempt(liveAttempt());
      t.outcome(ilc::TRIAL_COMPLETED);
      t.theta_m(std::vector<double>(n_ + 1, 0.0));
      t.arm_acc(std::vector<double>(n_ + 1, 0.0));
      t.theta_a_encoder(std::vector<double>(n_ + 1, 0.0));
      t.u(std::vector<double>(n_, 0.0));
    }
    const std::int32_t real = t.trial();
    using PT = ilc::PlantTrial;
    constexpr Refused kForm = Refused::kMalformed;
    constexpr Refused kContext = Refused::kInContext;
    if (plant_trial_ && real < k) {
      send(plant_trial_w_, kP, "stale_trial_copy", t);
      sendChanged(plant_trial_w_, kP, "attempt_zero", t, [](PT& b) { b.attempt(0); }, kForm);
    }
    t.trial(k);
    t.attempt(liveAttempt());  // posing as the record of the attempt under way
    auto plant = [&](const char* name, auto change, Refused refused = Refused::kMalformed) {
      sendChanged(plant_trial_w_, kP, name, t, change, refused);
    };
    plant("theta_a_encoder_nan", [](PT& b) { b.theta_a_encoder()[7] = kNaN; });
    plant("arm_acc_-inf", [](PT& b) { b.arm_acc()[11] = -kInf; });
    plant("short", [&](PT& b) { b.theta_m().resize(n_ - 5); });
    plant("u_too_long", [&](PT& b) { b.u().resize(n_ + 1); });
    plant("unknown_outcome", [](PT& b) { b.outcome(static_cast<ilc::TrialOutcome>(7)); });
    if (oversized)
      plant("oversized", [](PT& b) { b.theta_m().resize(ilc::kMaxTrialSamples, 0.0); });
    if (started) plant("unknown_trial", [&](PT& b) { b.trial(k + 1000); }, kContext);
    plant("negative_trial", [](PT& b) { b.trial(-5); }, kContext);
    plant("unknown_plant", [](PT& b) { b.plant_id(kStranger); }, kContext);

    const char* kT = "flexarm/estimate_trial";
    ilc::EstimateTrial e;
    if (estimate_trial_) {
      e = *estimate_trial_;
    } else {
      e.plant_id(plant_);
      e.attempt(liveAttempt());
      e.estimator("accelerometer");
      e.theta_a_hat(std::vector<double>(n_ + 1, 0.0));
    }
    using ET = ilc::EstimateTrial;
    if (estimate_trial_ && e.trial() < k) {
      send(estimate_trial_w_, kT, "stale_trial_copy", e);
      sendChanged(estimate_trial_w_, kT, "attempt_zero", e, [](ET& b) { b.attempt(0); }, kForm);
    }
    e.trial(k);
    e.attempt(liveAttempt());
    auto estimate = [&](const char* name, auto change, Refused refused = Refused::kMalformed) {
      sendChanged(estimate_trial_w_, kT, name, e, change, refused);
    };
    estimate("theta_a_hat_nan", [](ET& b) { b.theta_a_hat()[3] = kNaN; });
    estimate("short", [&](ET& b) { b.theta_a_hat().resize(n_); });
    estimate("missing_beyond_N",
             [&](ET& b) { b.missing({2, static_cast<std::uint32_t>(n_ + 9)}); });
    estimate("missing_out_of_order", [](ET& b) { b.missing({9, 4}); });
    if (oversized) {
      estimate("oversized", [](ET& b) { b.theta_a_hat().resize(ilc::kMaxTrialSamples, 0.0); });
      estimate("missing_oversized", [](ET& b) {
        b.missing(std::vector<std::uint32_t>(ilc::kMaxTrialSamples, 0));
      });
    }
    if (started) estimate("unknown_trial", [&](ET& b) { b.trial(k + 1000); }, kContext);
    estimate("unknown_plant", [](ET& b) { b.plant_id(kStranger); }, kContext);

    // Command records: well-formed but of no attempt the plant ran (stamps 1 .. N, long
    // before any trial started), and broken ones.
    const char* kM = "flexarm/command_trial";
    ilc::CommandTrial m;
    m.plant_id(plant_);
    m.trial(k);
    m.attempt(liveAttempt());
    std::vector<std::uint64_t> stamps(n_);
    for (std::uint32_t t = 0; t < n_; ++t) stamps[t] = t + 1;
    m.sensor_stamp_ns(stamps);
    m.u_fb(std::vector<double>(n_, 0.0));
    m.u_ilc(std::vector<double>(n_, 0.0));
    m.u(std::vector<double>(n_, 0.0));
    send(command_trial_w_, kM, "no_such_attempt", m);
    using CT = ilc::CommandTrial;
    auto command = [&](const char* name, auto change, Refused refused = Refused::kMalformed) {
      sendChanged(command_trial_w_, kM, name, m, change, refused);
    };
    command("attempt_zero", [](CT& b) { b.attempt(0); });  // and of no attempt
    command("u_nan", [](CT& b) { b.u()[4] = kNaN; });
    command("u_fb_inf", [](CT& b) { b.u_fb()[9] = kInf; });
    command("short", [&](CT& b) { b.u_ilc().resize(n_ - 3); });
    command("stamps_not_increasing",
            [](CT& b) { b.sensor_stamp_ns()[6] = b.sensor_stamp_ns()[5]; });
    if (k >= 2) command("stale_trial", [&](CT& b) { b.trial(k - 2); }, kContext);
    if (oversized) command("oversized", [](CT& b) { b.u().resize(ilc::kMaxTrialSamples, 0.0); });
    if (started) command("unknown_trial", [&](CT& b) { b.trial(k + 1000); }, kContext);
    command("unknown_plant", [](CT& b) { b.plant_id(kStranger); }, kContext);
  }

  void controlStateStatus(std::int32_t k, bool started) {
    const char* kK = "flexarm/trial_control";
    ilc::TrialControl c;
    c.plant_id(plant_);
    c.trial(k);
    c.attempt(liveAttempt());
    c.command(ilc::TRIAL_RESET);
    c.samples(n_ + 1);
    sendMalformed(control_w_, kK, "wrong_samples", c);
    c.samples(n_);
    c.command(ilc::TRIAL_START);
    c.trial(-3);
    c.attempt(1);
    send(control_w_, kK, "negative_trial", c);
    c.trial(k);
    c.attempt(liveAttempt());
    c.command(static_cast<ilc::TrialCommandKind>(99));
    sendMalformed(control_w_, kK, "unknown_command", c);
    if (started && k >= 2) {
      c.command(ilc::TRIAL_START);
      c.trial(k - 2);
      c.attempt(1);
      send(control_w_, kK, "stale_start", c);
      c.command(ilc::TRIAL_RESET);
      send(control_w_, kK, "stale_reset", c);
      c.attempt(0);  // and of an earlier trial
      sendMalformed(control_w_, kK, "attempt_zero", c);
    }
    c.trial(k);
    c.attempt(liveAttempt());
    c.command(ilc::EXPERIMENT_DONE);
    c.plant_id(kStranger);
    send(control_w_, kK, "unknown_plant_done", c);

    const char* kZ = "flexarm/trial_state";
    ilc::TrialState s;
    s.plant_id(plant_);
    s.trial(k);
    s.attempt(liveAttempt());
    s.phase(static_cast<ilc::TrialPhase>(42));
    s.index(0);
    sendMalformed(state_w_, kZ, "unknown_phase", s);
    s.phase(ilc::PHASE_RUNNING);
    s.index(n_ + 4);
    sendMalformed(state_w_, kZ, "index_beyond_N", s);
    s.index(0);
    if (started) {
      s.phase(ilc::PHASE_READY);
      s.trial(k + 1000);
      s.attempt(1);
      send(state_w_, kZ, "unknown_trial", s);
      if (k >= 2) {
        s.trial(k - 2);
        send(state_w_, kZ, "stale_trial", s);
        s.attempt(0);  // and of an earlier trial
        sendMalformed(state_w_, kZ, "attempt_zero", s);
      }
    }
    s.attempt(liveAttempt());
    s.trial(k);
    s.plant_id(kStranger);
    send(state_w_, kZ, "unknown_plant", s);

    const char* kQ = "flexarm/status";
    ilc::ServiceStatus q;
    q.plant_id(plant_);
    q.role(static_cast<ilc::ServiceRole>(77));
    q.ready_trial(k);
    send(status_w_, kQ, "unknown_role", q);
    q.role(ilc::ROLE_CONTROLLER);
    q.ready_trial(-5);
    send(status_w_, kQ, "negative_ready_trial", q);
    if (started) {
      q.ready_trial(1000000);
      send(status_w_, kQ, "unknown_ready_trial", q);
    }
  }

  int per_trial_;
  int rounds_in_trial_ = 0;
  std::uint32_t plant_;
  std::uint32_t n_;
  double T_;
  double u_max_;
  std::chrono::milliseconds period_;
  std::shared_ptr<dds::Notifier> notifier_;
  dds::DdsParticipant participant_;
  dds::Writer<ilc::SensorSample> sensor_w_;
  dds::Writer<ilc::ActuatorCommand> command_w_;
  dds::Writer<ilc::ArmAngleEstimate> estimate_w_;
  dds::Writer<ilc::IlcInput> input_w_;
  dds::Writer<ilc::PlantTrial> plant_trial_w_;
  dds::Writer<ilc::EstimateTrial> estimate_trial_w_;
  dds::Writer<ilc::CommandTrial> command_trial_w_;
  dds::Writer<ilc::TrialControl> control_w_;
  dds::Writer<ilc::TrialState> state_w_;
  dds::Writer<ilc::ServiceStatus> status_w_;
  std::unique_ptr<dds::Reader<ilc::SensorSample>> sensor_r_;
  std::unique_ptr<dds::Reader<ilc::ActuatorCommand>> command_r_;
  std::unique_ptr<dds::Reader<ilc::ArmAngleEstimate>> estimate_r_;
  std::unique_ptr<dds::Reader<ilc::PlantTrial>> plant_trial_r_;
  std::unique_ptr<dds::Reader<ilc::EstimateTrial>> estimate_trial_r_;
  std::unique_ptr<dds::Reader<ilc::TrialControl>> control_r_;

  std::int32_t trial_ = -1;  // the latest trial seen in the sensor stream
  std::optional<protocol::AttemptId> live_;  // and its attempt
  std::deque<ilc::SensorSample> sensors_;
  std::deque<ilc::ActuatorCommand> commands_;
  std::optional<ilc::ArmAngleEstimate> estimate_;
  std::optional<ilc::PlantTrial> plant_trial_;
  std::optional<ilc::EstimateTrial> estimate_trial_;
  std::uint64_t rounds_ = 0;
  std::uint64_t refused_ = 0;
  std::map<std::string, std::map<std::string, std::uint64_t>> sent_;
  std::map<std::string, std::map<std::string, std::string>> expected_;  // topic, case: text
  std::uint64_t not_malformed_ = 0;
};

}  // namespace
}  // namespace flexarm

int main(int argc, char** argv) {
  int period_ms = 10;
  int per_trial = 3;
  double timeout_s = 600.0;
  std::string report;
  return flexarm::node::runService(
      argc, argv, "inject",
      [&](CLI::App& app) {
        app.add_option("--period", period_ms, "milliseconds between rounds of bad messages")
            ->check(CLI::Range(1, 10000))
            ->capture_default_str();
        app.add_option("--rounds", per_trial, "rounds of bad messages per trial")
            ->check(CLI::Range(1, 1000))
            ->capture_default_str();
        app.add_option("--timeout", timeout_s, "stop after this many seconds")
            ->check(CLI::PositiveNumber)
            ->capture_default_str();
        app.add_option("--report", report, "JSON file: messages published per topic and case");
      },
      [&](const flexarm::node::ServiceOptions& o) {
        flexarm::Injector injector(o, std::chrono::milliseconds(period_ms), per_trial);
        return injector.run(timeout_s, report);
      });
}
