#include "bench_loop/ping_pong.hpp"

#include <time.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <functional>
#include <memory>
#include <stdexcept>
#include <thread>

#include <fastdds/dds/core/LoanableSequence.hpp>
#include <fastdds/dds/core/condition/StatusCondition.hpp>
#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>

#include "dds/idl_types.hpp"

namespace flexarm::bench {
namespace {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

constexpr const char* kPingTopic = "flexarm_bench/ping";
constexpr const char* kPongTopic = "flexarm_bench/pong";
constexpr std::uint32_t kStopIndex = 0xffffffffu;

std::atomic<bool> g_stop{false};
extern "C" void onStopSignal(int) { g_stop.store(true); }

std::uint64_t nowNs() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000000ull +
         static_cast<std::uint64_t>(ts.tv_nsec);
}

void sleepUntil(std::uint64_t deadline_ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns / 1000000000ull);
  ts.tv_nsec = static_cast<long>(deadline_ns % 1000000000ull);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

// Takes every sample of `reader` and calls f on the valid ones, with or without loans.
template <class T, class F>
void takeAll(fdds::DataReader& reader, bool loans, F&& f) {
  if (loans) {
    fdds::LoanableSequence<T> data;
    fdds::SampleInfoSeq infos;
    while (reader.take(data, infos) == ReturnCode_t::RETCODE_OK) {
      for (fdds::LoanableCollection::size_type i = 0; i < data.length(); ++i)
        if (infos[i].valid_data) f(data[i]);
      reader.return_loan(data, infos);
    }
    return;
  }
  T sample;
  fdds::SampleInfo info;
  while (reader.take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK)
    if (info.valid_data) f(sample);
}

// Writes one sample filled by f, from a loaned buffer or a local one.
template <class T, class F>
bool send(fdds::DataWriter& writer, bool loans, F&& f) {
  if (loans) {
    void* buffer = nullptr;
    if (writer.loan_sample(buffer, fdds::DataWriter::LoanInitializationKind::
                                       CONSTRUCTED_LOAN_INITIALIZATION) !=
        ReturnCode_t::RETCODE_OK)
      return false;
    f(*static_cast<T*>(buffer));
    if (!writer.write(buffer)) {
      writer.discard_loan(buffer);
      return false;
    }
    return true;
  }
  T sample;
  f(sample);
  return writer.write(&sample);
}

// One side's participant, writer and reader, deleted in the destructor.
class Side {
 public:
  Side(const PingPongOptions& o, const std::string& out_topic, std::string_view out_type,
       const std::string& in_topic, std::string_view in_type, fdds::DataReaderListener* listener) {
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    if (!o.profile_file.empty() &&
        factory->load_XML_profiles_file(o.profile_file) != ReturnCode_t::RETCODE_OK)
      throw std::runtime_error("cannot load the XML profiles '" + o.profile_file + "'");
    fdds::DomainParticipantQos pqos = factory->get_default_participant_qos();
    if (factory->get_participant_qos_from_profile(o.participant_profile, pqos) !=
        ReturnCode_t::RETCODE_OK)
      throw std::runtime_error("unknown participant profile '" + o.participant_profile + "'");
    if (o.transport == "udp") {
      auto& transports = pqos.transport().user_transports;
      for (auto it = transports.begin(); it != transports.end();) {
        if (std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(*it))
          it = transports.erase(it);
        else
          ++it;
      }
    }
    dds::register_idl_type_objects();
    participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(o.domain_id), pqos);
    if (participant_ == nullptr) throw std::runtime_error("cannot create the participant");
    dds::register_idl_types(*participant_);
    fdds::Publisher* pub = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    fdds::Subscriber* sub = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    fdds::Topic* out = participant_->create_topic(out_topic, std::string(out_type),
                                                  fdds::TOPIC_QOS_DEFAULT);
    fdds::Topic* in =
        participant_->create_topic(in_topic, std::string(in_type), fdds::TOPIC_QOS_DEFAULT);
    if (!pub || !sub || !out || !in) throw std::runtime_error("cannot create the topics");

    fdds::DataWriterQos wqos;
    if (pub->get_datawriter_qos_from_profile(o.writer_profile, wqos) != ReturnCode_t::RETCODE_OK)
      throw std::runtime_error("unknown data_writer profile '" + o.writer_profile + "'");
    fdds::DataReaderQos rqos;
    if (sub->get_datareader_qos_from_profile(o.reader_profile, rqos) != ReturnCode_t::RETCODE_OK)
      throw std::runtime_error("unknown data_reader profile '" + o.reader_profile + "'");
    if (o.transport == "udp" || o.data_sharing == "off") {
      wqos.data_sharing().off();
      rqos.data_sharing().off();
    }
    if (o.reliability == "best_effort") {
      wqos.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
      rqos.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
    }
    writer_ = pub->create_datawriter(out, wqos);
    reader_ = sub->create_datareader(
        in, rqos, listener,
        listener ? fdds::StatusMask::data_available() : fdds::StatusMask::none());
    if (!writer_ || !reader_) throw std::runtime_error("cannot create the writer or the reader");
  }

  ~Side() {
    if (participant_ != nullptr) {
      if (reader_ != nullptr) reader_->set_listener(nullptr);
      participant_->delete_contained_entities();
      fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
    }
  }

  Side(const Side&) = delete;
  Side& operator=(const Side&) = delete;

  bool matched() const {
    fdds::PublicationMatchedStatus w;
    fdds::SubscriptionMatchedStatus r;
    writer_->get_publication_matched_status(w);
    reader_->get_subscription_matched_status(r);
    return w.current_count > 0 && r.current_count > 0;
  }

  fdds::DataWriter& writer() { return *writer_; }
  fdds::DataReader& reader() { return *reader_; }

 private:
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::DataWriter* writer_ = nullptr;
  fdds::DataReader* reader_ = nullptr;
};

// Runs `on_data` on every data-available event of `reader`, waiting in the calling thread on a
// WaitSet, until `done()`.
template <class OnData, class Done>
void waitsetLoop(fdds::DataReader& reader, OnData&& on_data, Done&& done) {
  fdds::StatusCondition& condition = reader.get_statuscondition();
  condition.set_enabled_statuses(fdds::StatusMask::data_available());
  fdds::WaitSet waitset;
  waitset.attach_condition(condition);
  fdds::ConditionSeq active;
  while (!done()) {
    if (waitset.wait(active, eprosima::fastrtps::Duration_t(0, 50000000)) ==
        ReturnCode_t::RETCODE_OK)
      on_data();
  }
  waitset.detach_condition(condition);
}

// Calls `f` for every data-available event of a reader, in the listener thread.
class CallbackListener final : public fdds::DataReaderListener {
 public:
  explicit CallbackListener(std::function<void(fdds::DataReader&)> f) : f_(std::move(f)) {}
  void on_data_available(fdds::DataReader* reader) override { f_(*reader); }

 private:
  std::function<void(fdds::DataReader&)> f_;
};

}  // namespace

void PingPongOptions::validate() const {
  auto one_of = [](const std::string& name, const std::string& v,
                   std::initializer_list<const char*> allowed) {
    for (const char* a : allowed)
      if (v == a) return;
    std::string list;
    for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
    throw std::invalid_argument(name + " must be one of " + list + ", got '" + v + "'");
  };
  one_of("--transport", transport, {"default", "udp"});
  one_of("--data-sharing", data_sharing, {"profile", "off"});
  one_of("--reliability", reliability, {"profile", "best_effort"});
  one_of("--wake", wake, {"listener", "waitset"});
  if (!std::isfinite(rate_hz) || rate_hz <= 0.0)
    throw std::invalid_argument("--rate must be finite and > 0, got " + std::to_string(rate_hz));
  if (!std::isfinite(seconds) || seconds <= 0.0)
    throw std::invalid_argument("--seconds must be finite and > 0, got " + std::to_string(seconds));
  if (rate_hz * seconds > 1e8)
    throw std::invalid_argument("--rate x --seconds must be at most 1e8 pings");
}

std::vector<std::int64_t> runPing(const PingPongOptions& o) {
  o.validate();
  const auto count = static_cast<std::size_t>(std::llround(o.rate_hz * o.seconds));
  const std::size_t total = count + static_cast<std::size_t>(std::max(0, o.warmup));
  std::vector<std::uint64_t> sent(total, 0);
  std::unique_ptr<std::atomic<std::uint64_t>[]> arrival(new std::atomic<std::uint64_t>[total]);
  for (std::size_t i = 0; i < total; ++i) arrival[i].store(0, std::memory_order_relaxed);

  auto on_data = [&](fdds::DataReader& reader) {
    takeAll<ilc::ActuatorCommand>(reader, o.loans, [&](const ilc::ActuatorCommand& c) {
      const std::uint64_t now = nowNs();
      if (c.index() < total) {
        std::uint64_t expected = 0;
        arrival[c.index()].compare_exchange_strong(expected, now, std::memory_order_release);
      }
    });
  };
  CallbackListener listener(on_data);
  const bool use_listener = o.wake == "listener";
  Side side(o, kPingTopic, dds::IdlType<ilc::SensorSample>::kTypeName, kPongTopic,
            dds::IdlType<ilc::ActuatorCommand>::kTypeName, use_listener ? &listener : nullptr);

  const auto match_deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!side.matched()) {
    if (std::chrono::steady_clock::now() > match_deadline)
      throw std::runtime_error("ping: no pong matched within 20 s");
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // both directions settle

  std::atomic<bool> sending_done{false};
  std::thread waiter;
  if (!use_listener)
    waiter = std::thread([&] {
      waitsetLoop(side.reader(), [&] { on_data(side.reader()); },
                  [&] { return sending_done.load(); });
    });

  const auto period_ns = 1e9 / o.rate_hz;
  const std::uint64_t t0 = nowNs() + 1000000;
  for (std::size_t i = 0; i < total; ++i) {
    sleepUntil(t0 + static_cast<std::uint64_t>(std::llround(static_cast<double>(i) * period_ns)));
    sent[i] = nowNs();
    send<ilc::SensorSample>(side.writer(), o.loans, [&](ilc::SensorSample& s) {
      s.plant_id(0);
      s.trial(0);
      s.index(static_cast<std::uint32_t>(i));
      s.stamp_ns(sent[i]);
      s.theta_m(1e-3 * static_cast<double>(i));
      s.arm_acc(0.0);
      s.theta_a_encoder(0.0);
    });
  }
  std::this_thread::sleep_for(std::chrono::seconds(1));  // the last replies
  for (int k = 0; k < 5; ++k) {
    send<ilc::SensorSample>(side.writer(), o.loans, [](ilc::SensorSample& s) {
      s.index(kStopIndex);
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  sending_done = true;
  if (waiter.joinable()) waiter.join();

  std::vector<std::int64_t> rtt;
  rtt.reserve(count);
  for (std::size_t i = total - count; i < total; ++i) {
    const std::uint64_t a = arrival[i].load(std::memory_order_acquire);
    rtt.push_back(a == 0 ? -1 : static_cast<std::int64_t>(a - sent[i]));
  }
  return rtt;
}

std::uint64_t runPong(const PingPongOptions& o, double idle_s) {
  o.validate();
  std::signal(SIGTERM, onStopSignal);
  std::signal(SIGINT, onStopSignal);
  std::atomic<bool> done{false};
  std::atomic<std::uint64_t> replies{0};
  std::atomic<std::uint64_t> last_ping{0};
  std::atomic<Side*> side_ptr{nullptr};
  auto on_data = [&](fdds::DataReader& reader) {
    Side* side = side_ptr.load();
    if (side == nullptr) return;  // not constructed yet: taken with the next sample
    takeAll<ilc::SensorSample>(reader, o.loans, [&](const ilc::SensorSample& s) {
      if (s.index() == kStopIndex) {
        done = true;
        return;
      }
      send<ilc::ActuatorCommand>(side->writer(), o.loans, [&](ilc::ActuatorCommand& c) {
        c.plant_id(s.plant_id());
        c.trial(s.trial());
        c.index(s.index());
        c.sensor_stamp_ns(s.stamp_ns());
        c.u_fb(-s.theta_m());
        c.u_ilc(0.0);
        c.u(-s.theta_m());
      });
      replies.fetch_add(1, std::memory_order_relaxed);
      last_ping.store(nowNs(), std::memory_order_relaxed);
    });
  };
  CallbackListener listener(on_data);
  const bool use_listener = o.wake == "listener";
  Side side(o, kPongTopic, dds::IdlType<ilc::ActuatorCommand>::kTypeName, kPingTopic,
            dds::IdlType<ilc::SensorSample>::kTypeName, use_listener ? &listener : nullptr);
  side_ptr = &side;
  auto finished = [&] {
    if (done.load() || g_stop.load()) return true;
    const std::uint64_t last = last_ping.load(std::memory_order_relaxed);
    return last != 0 && nowNs() - last > static_cast<std::uint64_t>(idle_s * 1e9);
  };
  if (use_listener) {
    while (!finished()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  } else {
    waitsetLoop(side.reader(), [&] { on_data(side.reader()); }, finished);
  }
  return replies.load();
}

}  // namespace flexarm::bench
