#pragma once
/// Typed DataWriter / DataReader wrappers with the counters every service reports:
/// deadline misses, gaps in `seq`, liveliness changes, sample losses and rejected samples.
///
/// Construction and destruction are not real-time safe. `Writer::write()` and `Reader::take()`
/// are meant for the real-time thread: for the bounded plain types of the real-time topics they
/// do not allocate (checked by tests/unit/dds); they do take Fast DDS's internal history mutex,
/// which its receive thread holds only while inserting a sample (docs/architecture.md).

#include <atomic>
#include <cstdint>
#include <stdexcept>
#include <string>

#include <fastdds/dds/core/status/StatusMask.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "dds/participant.hpp"
#include "dds/qos.hpp"
#include "dds/wakeup.hpp"
#include "rt/clock.hpp"

namespace exo::dds {

/// Counters of one reader; written by Fast DDS's listener thread and the taking thread,
/// read by the status thread.
struct ReaderCounters {
  std::atomic<std::uint64_t> received{0};             ///< valid samples taken
  std::atomic<std::uint64_t> deadline_missed{0};      ///< requested deadline missed (total)
  std::atomic<std::uint64_t> liveliness_lost{0};      ///< a matched writer stopped asserting
  std::atomic<std::uint64_t> liveliness_regained{0};  ///< a writer became alive again
  std::atomic<std::uint64_t> samples_lost{0};         ///< reported lost by DDS
  std::atomic<std::uint64_t> samples_rejected{0};     ///< rejected by DDS (resource limits)
  std::atomic<std::uint64_t> invalid{0};              ///< refused by the service's validation
  std::atomic<std::uint64_t> seq_gaps{0};             ///< samples missing by `seq`
  std::atomic<std::uint64_t> seq_regressions{0};      ///< `seq` went backwards or repeated
  std::atomic<std::int32_t> writers_alive{0};         ///< matched writers currently alive
  std::atomic<std::int32_t> writers_matched{0};
  std::atomic<std::int64_t> last_deadline_miss_ns{0};    ///< CLOCK_MONOTONIC of the last miss
  std::atomic<std::int64_t> last_liveliness_lost_ns{0};  ///< CLOCK_MONOTONIC of the last loss
};

struct WriterCounters {
  std::atomic<std::uint64_t> written{0};
  std::atomic<std::uint64_t> failed{0};
  std::atomic<std::uint64_t> deadline_missed{0};  ///< offered deadline missed (total)
  std::atomic<std::uint64_t> liveliness_lost{0};
  std::atomic<std::int32_t> readers_matched{0};
};

namespace detail {
template <typename T>
concept HasSeq = requires(const T& t) {
  t.seq();
};
}  // namespace detail

/// Typed writer. `PubSub` is a fastddsgen `XPubSubType`.
template <typename PubSub>
class Writer final : private fdds::DataWriterListener {
 public:
  using Sample = typename PubSub::type;

  Writer(Participant& participant, const std::string& topic_name, TopicClass cls) {
    const Sample registers_type_object{};  // generated constructor registers its TypeObject
    (void)registers_type_object;
    fdds::Topic* topic = participant.topic(topic_name, fdds::TypeSupport(new PubSub()));
    writer_ = participant.publisher()->create_datawriter(
        topic, writer_qos(participant.config().qos, cls), this, fdds::StatusMask::all());
    if (writer_ == nullptr) throw std::runtime_error("cannot create DataWriter for " + topic_name);
    publisher_ = participant.publisher();
  }
  ~Writer() override {
    if (writer_ != nullptr) {
      writer_->set_listener(nullptr);
      publisher_->delete_datawriter(writer_);
    }
  }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Publishes one sample; false (and counted) on failure. Real-time path (see file comment).
  bool write(const Sample& sample) noexcept {
    // DataWriter::write takes a non-const void*; it does not modify the sample.
    if (writer_->write(const_cast<Sample*>(&sample))) {
      counters_.written.fetch_add(1, std::memory_order_relaxed);
      return true;
    }
    counters_.failed.fetch_add(1, std::memory_order_relaxed);
    return false;
  }

  const WriterCounters& counters() const noexcept { return counters_; }
  fdds::DataWriter* get() const noexcept { return writer_; }

 private:
  void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& s) override {
    counters_.readers_matched.store(s.current_count, std::memory_order_relaxed);
  }
  void on_offered_deadline_missed(fdds::DataWriter*,
                                  const fdds::OfferedDeadlineMissedStatus& s) override {
    counters_.deadline_missed.store(static_cast<std::uint64_t>(s.total_count),
                                    std::memory_order_relaxed);
  }
  void on_liveliness_lost(fdds::DataWriter*, const fdds::LivelinessLostStatus& s) override {
    counters_.liveliness_lost.store(static_cast<std::uint64_t>(s.total_count),
                                    std::memory_order_relaxed);
  }

  fdds::Publisher* publisher_ = nullptr;
  fdds::DataWriter* writer_ = nullptr;
  WriterCounters counters_;
};

/// Metadata of a taken sample.
struct TakeInfo {
  std::int64_t source_timestamp_ns = 0;  ///< writer's clock (DDS source timestamp, realtime)
  std::int64_t received_ns = 0;          ///< CLOCK_MONOTONIC when take() returned it
};

/// Receives samples on Fast DDS's listener thread (see Reader::set_sink).
template <typename Sample>
class ReaderSink {
 public:
  virtual ~ReaderSink() = default;
  virtual void on_sample(const Sample& sample, const TakeInfo& info) noexcept = 0;
};

/// Typed reader. `PubSub` is a fastddsgen `XPubSubType`. When `wakeup` is given it is signalled
/// from Fast DDS's thread on every data arrival, so a real-time thread can poll() for input.
template <typename PubSub>
class Reader final : private fdds::DataReaderListener {
 public:
  using Sample = typename PubSub::type;

  /// Set-up only, before data flows: every sample is then taken on Fast DDS's listener thread
  /// and handed to `sink` (RtReader uses this so the real-time thread never calls into DDS).
  void set_sink(ReaderSink<Sample>* sink) noexcept { sink_ = sink; }

  /// `sink` (may be null) is the same as set_sink(), but set before the DataReader exists: no
  /// sample delivered at matching (transient-local history) can slip past it.
  Reader(Participant& participant, const std::string& topic_name, TopicClass cls,
         Wakeup* wakeup = nullptr, ReaderSink<Sample>* sink = nullptr)
      : wakeup_(wakeup), sink_(sink) {
    const Sample registers_type_object{};
    (void)registers_type_object;
    fdds::Topic* topic = participant.topic(topic_name, fdds::TypeSupport(new PubSub()));
    reader_ = participant.subscriber()->create_datareader(
        topic, reader_qos(participant.config().qos, cls), this, fdds::StatusMask::all());
    if (reader_ == nullptr) throw std::runtime_error("cannot create DataReader for " + topic_name);
    subscriber_ = participant.subscriber();
  }
  ~Reader() override {
    if (reader_ != nullptr) {
      reader_->set_listener(nullptr);
      subscriber_->delete_datareader(reader_);
    }
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  /// Takes the next valid sample into `out`; false when none is waiting. Counts gaps in `seq`
  /// for types that have one. Real-time path (see file comment).
  bool take(Sample& out, TakeInfo* meta = nullptr) noexcept {
    fdds::SampleInfo info;
    while (reader_->take_next_sample(&out, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      counters_.received.fetch_add(1, std::memory_order_relaxed);
      if constexpr (detail::HasSeq<Sample>) note_seq(static_cast<std::uint64_t>(out.seq()));
      if (meta != nullptr) {
        meta->source_timestamp_ns = info.source_timestamp.to_ns();
        meta->received_ns = rt::now_ns();
      }
      return true;
    }
    return false;
  }

  /// Takes everything waiting and leaves the newest in `out`; false when nothing was waiting.
  bool take_latest(Sample& out, TakeInfo* meta = nullptr) noexcept {
    bool any = false;
    while (take(out, meta)) any = true;
    return any;
  }

  /// The service refused a taken sample (validation failed).
  void note_invalid() noexcept { counters_.invalid.fetch_add(1, std::memory_order_relaxed); }

  const ReaderCounters& counters() const noexcept { return counters_; }
  bool writer_alive() const noexcept {
    return counters_.writers_alive.load(std::memory_order_relaxed) > 0;
  }
  fdds::DataReader* get() const noexcept { return reader_; }

 private:
  void note_seq(std::uint64_t seq) noexcept {
    if (have_seq_) {
      if (seq > last_seq_ + 1) {
        counters_.seq_gaps.fetch_add(seq - last_seq_ - 1, std::memory_order_relaxed);
      } else if (seq <= last_seq_) {
        counters_.seq_regressions.fetch_add(1, std::memory_order_relaxed);
      }
    }
    have_seq_ = true;
    last_seq_ = seq;
  }

  void on_data_available(fdds::DataReader*) override {
    if (sink_ != nullptr) {
      TakeInfo info;
      while (take(listener_sample_, &info)) sink_->on_sample(listener_sample_, info);
    }
    if (wakeup_ != nullptr) wakeup_->signal();
  }
  void on_subscription_matched(fdds::DataReader*,
                               const fdds::SubscriptionMatchedStatus& s) override {
    counters_.writers_matched.store(s.current_count, std::memory_order_relaxed);
    if (wakeup_ != nullptr) wakeup_->signal();
  }
  void on_requested_deadline_missed(fdds::DataReader*,
                                    const fdds::RequestedDeadlineMissedStatus& s) override {
    counters_.last_deadline_miss_ns.store(rt::now_ns(), std::memory_order_relaxed);
    counters_.deadline_missed.store(static_cast<std::uint64_t>(s.total_count),
                                    std::memory_order_relaxed);
    if (wakeup_ != nullptr) wakeup_->signal();
  }
  void on_liveliness_changed(fdds::DataReader*, const fdds::LivelinessChangedStatus& s) override {
    counters_.writers_alive.store(s.alive_count, std::memory_order_relaxed);
    if (s.not_alive_count_change > 0) {
      counters_.last_liveliness_lost_ns.store(rt::now_ns(), std::memory_order_relaxed);
      counters_.liveliness_lost.fetch_add(static_cast<std::uint64_t>(s.not_alive_count_change),
                                          std::memory_order_relaxed);
    }
    if (s.alive_count_change > 0 && s.not_alive_count_change < 0) {
      counters_.liveliness_regained.fetch_add(static_cast<std::uint64_t>(s.alive_count_change),
                                              std::memory_order_relaxed);
    }
    if (wakeup_ != nullptr) wakeup_->signal();
  }
  void on_sample_lost(fdds::DataReader*, const fdds::SampleLostStatus& s) override {
    counters_.samples_lost.store(static_cast<std::uint64_t>(s.total_count),
                                 std::memory_order_relaxed);
  }
  void on_sample_rejected(fdds::DataReader*, const fdds::SampleRejectedStatus& s) override {
    counters_.samples_rejected.store(static_cast<std::uint64_t>(s.total_count),
                                     std::memory_order_relaxed);
  }

  Wakeup* wakeup_;
  ReaderSink<Sample>* sink_ = nullptr;
  Sample listener_sample_;  // listener thread only
  fdds::Subscriber* subscriber_ = nullptr;
  fdds::DataReader* reader_ = nullptr;
  ReaderCounters counters_;
  bool have_seq_ = false;       // taking thread only
  std::uint64_t last_seq_ = 0;  // taking thread only
};

}  // namespace exo::dds
