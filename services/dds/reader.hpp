// Reader<T>: a typed DataReader on one topic whose listener only takes samples and hands them
// to the application's loop.
//
// Two modes, chosen at construction:
//   ReaderMode::Queue   every valid sample is kept, in arrival order, in an unbounded queue
//                       (trial-level topics, control, status: nothing may be skipped);
//   ReaderMode::Latest  only the newest valid sample is kept (loop topics: a late sample is
//                       worth less than the next one);
//   ReaderMode::Callback nothing is kept: a function given at construction is called with
//                       every valid sample in the listener thread, as it is taken (the loop
//                       topics' fast path: the controller answers there, the plant stamps the
//                       arrival time there). The function must be quick and must not throw.
// Samples whose SampleInfo.valid_data is false (dispose/unregister notices) are dropped.
// The listener neither logs nor computes; several readers can share one Notifier so that one
// loop can wait for any of them (see notifier.hpp).
#pragma once

#include <algorithm>
#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <time.h>

#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "dds/idl_types.hpp"
#include "dds/notifier.hpp"
#include "dds/participant.hpp"

namespace flexarm::dds {

enum class ReaderMode { Queue, Latest, Callback };

// Which participant wrote a sample: the 12-byte GUID prefix of its writer (the same for every
// writer of one DomainParticipant).
struct WriterParticipant {
  std::array<std::uint8_t, 12> prefix{};

  friend bool operator==(const WriterParticipant& a, const WriterParticipant& b) noexcept {
    return a.prefix == b.prefix;
  }
  friend bool operator!=(const WriterParticipant& a, const WriterParticipant& b) noexcept {
    return !(a == b);
  }
  // "01.0f.c4.2b.…": the prefix in hex, as Fast DDS tools print a GUID prefix.
  std::string text() const;
};

// A sample, the participant that wrote it and its two times (Reader::drain_with_writers).
template <class T>
struct FromWriter {
  T sample;
  WriterParticipant writer;
  // SampleInfo.source_timestamp: when the writer wrote it, ns since the Unix epoch (Fast DDS
  // stamps it with the writer host's realtime clock); 0 when the sample carried none.
  std::uint64_t source_timestamp_ns = 0;
  // CLOCK_REALTIME when this reader's listener took it, ns since the Unix epoch.
  std::uint64_t reception_ns = 0;
};

namespace detail {

// Receives the samples of one DataReader; called from Fast DDS's listener thread.
class SampleSink {
 public:
  virtual void take_all(eprosima::fastdds::dds::DataReader& reader) noexcept = 0;

 protected:
  ~SampleSink() = default;
};

// The untyped part of Reader<T>: creation, matching, deletion.
class ReaderEndpoint {
 public:
  // `sink` must outlive the endpoint. Throws std::runtime_error when `profile` is not a known
  // data_reader profile (naming it and the profiles file to load) or when Fast DDS cannot
  // create the DataReader; throws what DdsParticipant::topic throws.
  ReaderEndpoint(DdsParticipant& participant, std::string_view topic_name,
                 std::string_view type_name, std::string_view profile, SampleSink& sink);
  ~ReaderEndpoint();
  ReaderEndpoint(const ReaderEndpoint&) = delete;
  ReaderEndpoint& operator=(const ReaderEndpoint&) = delete;

  std::size_t matched() const noexcept;
  std::uint64_t incompatible_qos() const noexcept;
  bool wait_for_matched(std::size_t n, std::chrono::milliseconds timeout) const noexcept;
  const std::string& topic_name() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace detail

// RAII DataReader for the IDL type T. Non-copyable, non-movable (Fast DDS holds its
// listener). All member functions are thread-safe. The participant's entities stay alive as
// long as the reader does.
template <class T>
class Reader {
 public:
  using Type = T;

  // Creates a DataReader on `topic_name` with the QoS of data_reader profile `profile`.
  // `notifier`: shared with other readers to wait on all of them; null: a private one.
  // Throws std::invalid_argument when `topic_name` is a system topic of another type, and
  // std::runtime_error when the profile is unknown or Fast DDS returns null.
  Reader(DdsParticipant& participant, std::string_view topic_name, std::string_view profile,
         ReaderMode mode, std::shared_ptr<Notifier> notifier = nullptr)
      : store_(mode, notifier ? std::move(notifier) : std::make_shared<Notifier>()),
        endpoint_(participant, topic_name, IdlType<T>::kTypeName, profile, store_) {}

  // ReaderMode::Callback: `on_sample` is called for every valid sample, in Fast DDS's listener
  // thread (one call at a time per reader). try_pop()/drain() then return nothing and
  // available() is 0. Throws as the constructor above, and std::invalid_argument when
  // `on_sample` is empty.
  using OnSample = std::function<void(const T&)>;
  Reader(DdsParticipant& participant, std::string_view topic_name, std::string_view profile,
         OnSample on_sample)
      : store_(ReaderMode::Callback, std::make_shared<Notifier>(),
               checked(std::move(on_sample), topic_name)),
        endpoint_(participant, topic_name, IdlType<T>::kTypeName, profile, store_) {}

  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  // The oldest queued sample (Queue) or the newest one (Latest), removed; nullopt when none.
  // Throws only what T's move constructor throws (std::bad_alloc at most).
  std::optional<T> try_pop() { return store_.pop(); }

  // Every sample held, oldest first, removed (Latest: at most one). Throws std::bad_alloc.
  std::vector<T> drain() { return store_.drain(); }

  // Queue mode: as drain(), with the participant that wrote each sample (e.g. to see two
  // participants announce one plant id), its source timestamp and when it was taken.
  // Latest and Callback: empty. Throws std::bad_alloc.
  std::vector<FromWriter<T>> drain_with_writers() { return store_.drain_with_writers(); }

  // Waits until a sample is available or the timeout passes; returns whether one is.
  // Returns at once when one is already available. Never throws.
  bool wait(std::chrono::milliseconds timeout) const noexcept {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      const std::uint64_t seen = store_.notifier().generation();
      if (store_.size() > 0) {
        return true;
      }
      if (!store_.notifier().wait_until_change(seen, deadline)) {
        return store_.size() > 0;
      }
    }
  }

  // Samples held now (Latest: 0 or 1). Never throws.
  std::size_t available() const noexcept { return store_.size(); }

  // Valid samples taken from DDS since construction, including any replaced in Latest mode.
  std::uint64_t received() const noexcept { return store_.received(); }

  // Remote writers currently matched. Never throws.
  std::size_t matched() const noexcept { return endpoint_.matched(); }

  // Writers that were discovered on the topic but refused for incompatible QoS. Never throws.
  std::uint64_t incompatible_qos() const noexcept { return endpoint_.incompatible_qos(); }

  // Waits until at least `n` writers are matched; returns whether they are. Never throws.
  bool wait_for_matched(std::size_t n, std::chrono::milliseconds timeout) const noexcept {
    return endpoint_.wait_for_matched(n, timeout);
  }

  ReaderMode mode() const noexcept { return store_.mode(); }
  Notifier& notifier() const noexcept { return store_.notifier(); }
  const std::string& topic_name() const noexcept { return endpoint_.topic_name(); }

 private:
  static OnSample checked(OnSample f, std::string_view topic_name) {
    if (!f) {
      throw std::invalid_argument("Reader on '" + std::string(topic_name) +
                                  "': ReaderMode::Callback needs a function");
    }
    return f;
  }

  class Store final : public detail::SampleSink {
   public:
    Store(ReaderMode mode, std::shared_ptr<Notifier> notifier, OnSample on_sample = {})
        : mode_(mode), notifier_(std::move(notifier)), on_sample_(std::move(on_sample)) {}

    // Listener thread: take everything, keep valid samples, wake the loop.
    void take_all(eprosima::fastdds::dds::DataReader& reader) noexcept override {
      eprosima::fastdds::dds::SampleInfo info;
      T sample;
      bool any = false;
      while (reader.take_next_sample(&sample, &info) ==
             eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) {
          continue;
        }
        if (on_sample_) {
          on_sample_(sample);
          std::lock_guard<std::mutex> lock(mutex_);
          ++received_;
          continue;
        }
        std::lock_guard<std::mutex> lock(mutex_);
        if (mode_ == ReaderMode::Queue) {
          queue_.push_back(std::move(sample));
          Origin o;
          const auto& prefix = info.sample_identity.writer_guid().guidPrefix.value;
          std::copy(std::begin(prefix), std::end(prefix), o.writer.prefix.begin());
          const std::int64_t source = info.source_timestamp.to_ns();
          o.source_timestamp_ns = source > 0 ? static_cast<std::uint64_t>(source) : 0;
          o.reception_ns = realtimeNs();
          origins_.push_back(o);
        } else {
          latest_ = std::move(sample);
        }
        ++received_;
        any = true;
      }
      if (any) {
        notifier_->notify();
      }
    }

    std::optional<T> pop() {
      std::lock_guard<std::mutex> lock(mutex_);
      std::optional<T> out;
      if (mode_ == ReaderMode::Latest) {
        out.swap(latest_);
      } else if (mode_ == ReaderMode::Callback) {
        return out;
      } else if (!queue_.empty()) {
        out.emplace(std::move(queue_.front()));
        queue_.pop_front();
        origins_.pop_front();
      }
      return out;
    }

    std::vector<T> drain() {
      std::vector<T> out;
      std::lock_guard<std::mutex> lock(mutex_);
      if (mode_ == ReaderMode::Latest) {
        if (latest_) {
          out.push_back(std::move(*latest_));
          latest_.reset();
        }
      } else {
        out.reserve(queue_.size());
        for (T& sample : queue_) {
          out.push_back(std::move(sample));
        }
        queue_.clear();
        origins_.clear();
      }
      return out;
    }

    std::vector<FromWriter<T>> drain_with_writers() {
      std::vector<FromWriter<T>> out;
      std::lock_guard<std::mutex> lock(mutex_);
      if (mode_ != ReaderMode::Queue) return out;
      out.reserve(queue_.size());
      for (std::size_t i = 0; i < queue_.size(); ++i) {
        const Origin& o = origins_[i];
        out.push_back(
            FromWriter<T>{std::move(queue_[i]), o.writer, o.source_timestamp_ns, o.reception_ns});
      }
      queue_.clear();
      origins_.clear();
      return out;
    }

    std::size_t size() const noexcept {
      std::lock_guard<std::mutex> lock(mutex_);
      return mode_ == ReaderMode::Latest ? (latest_ ? 1 : 0) : queue_.size();
    }

    std::uint64_t received() const noexcept {
      std::lock_guard<std::mutex> lock(mutex_);
      return received_;
    }

    ReaderMode mode() const noexcept { return mode_; }
    Notifier& notifier() const noexcept { return *notifier_; }

   private:
    // Queue: where a queued sample came from and when (FromWriter without the sample).
    struct Origin {
      WriterParticipant writer;
      std::uint64_t source_timestamp_ns = 0;
      std::uint64_t reception_ns = 0;
    };

    static std::uint64_t realtimeNs() noexcept {
      timespec ts{};
      ::clock_gettime(CLOCK_REALTIME, &ts);
      return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ULL +
             static_cast<std::uint64_t>(ts.tv_nsec);
    }

    const ReaderMode mode_;
    const std::shared_ptr<Notifier> notifier_;
    const OnSample on_sample_;  // ReaderMode::Callback only
    mutable std::mutex mutex_;
    std::deque<T> queue_;
    std::deque<Origin> origins_;  // Queue: the origin of each queued sample
    std::optional<T> latest_;
    std::uint64_t received_ = 0;
  };

  Store store_;                      // declared first: outlives the endpoint's listener
  detail::ReaderEndpoint endpoint_;  // deleted first, so no callback reaches a dead store
};

}  // namespace flexarm::dds
