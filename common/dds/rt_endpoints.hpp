#pragma once
/// Real-time endpoints: the real-time thread never calls into Fast DDS.
///
/// Fast DDS 2.9 allocates on its send path (the shared-memory transport allocates buffer
/// descriptors for every message) and takes its history mutexes on write and take, which its
/// own threads hold too. So the real-time thread only touches lock-free SPSC queues:
///
///   RtReader   Fast DDS's listener thread takes each sample and pushes it into a queue, then
///              signals the service's Wakeup; the real-time thread pops (no DDS call, no lock).
///   RtWriter   the real-time thread pushes into a queue and signals the PublisherThread, an
///              ordinary thread that does the DataWriter::write() (and so the allocation).
///
/// A full queue drops the sample and counts it (`queue_drops`); the real-time thread never
/// waits. See docs/architecture.md for the cost (one extra thread wake-up per written sample).

#include <pthread.h>
#include <sched.h>

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "dds/endpoints.hpp"
#include "rt/spsc_queue.hpp"

namespace exo::dds {

inline constexpr std::size_t kRtQueueDepth = 16;

/// Something the PublisherThread drains.
class Drainable {
 public:
  virtual ~Drainable() = default;
  /// Writes everything queued; called on the publisher thread.
  virtual void drain() noexcept = 0;
};

/// One ordinary thread per process that writes what RtWriters queued.
class PublisherThread {
 public:
  PublisherThread() = default;
  ~PublisherThread() { stop(); }
  PublisherThread(const PublisherThread&) = delete;
  PublisherThread& operator=(const PublisherThread&) = delete;

  /// Set-up only (before start()).
  void add(Drainable* d) { drainables_.push_back(d); }
  /// Starts the thread; fifo_priority > 0 asks for SCHED_FIFO (falls back silently to the
  /// default policy where refused; the caller logs the result of fifo_applied()).
  void start(int fifo_priority = 0) {
    if (thread_.joinable()) return;
    stop_.store(false);
    thread_ = std::thread([this] { run(); });
    if (fifo_priority > 0) {
      sched_param p{};
      p.sched_priority = fifo_priority;
      fifo_applied_ = pthread_setschedparam(thread_.native_handle(), SCHED_FIFO, &p) == 0;
    }
  }
  void stop() {
    if (!thread_.joinable()) return;
    stop_.store(true);
    wakeup_.signal();
    thread_.join();
  }
  /// Real-time safe: wakes the thread (one eventfd write).
  void notify() noexcept { wakeup_.signal(); }
  bool fifo_applied() const { return fifo_applied_; }

 private:
  void run() {
    while (!stop_.load(std::memory_order_relaxed)) {
      (void)Wakeup::wait_any({wakeup_.fd()}, 100'000'000);
      wakeup_.drain();
      for (Drainable* d : drainables_) d->drain();
    }
    for (Drainable* d : drainables_) d->drain();
  }
  std::vector<Drainable*> drainables_;
  Wakeup wakeup_;
  std::atomic<bool> stop_{false};
  bool fifo_applied_ = false;
  std::thread thread_;
};

/// Writer for the real-time thread: publish() queues, the PublisherThread writes.
template <typename PubSub>
class RtWriter final : public Drainable {
 public:
  using Sample = typename PubSub::type;

  RtWriter(Participant& participant, const std::string& topic, TopicClass cls,
           PublisherThread& publisher)
      : writer_(participant, topic, cls), publisher_(publisher) {
    publisher_.add(this);
  }

  /// Real-time safe: copies the sample into the queue and wakes the publisher thread.
  /// False (and counted in queue_drops) when the queue is full.
  bool publish(const Sample& sample) noexcept {
    if (!queue_.push(sample)) {
      queue_drops_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    publisher_.notify();
    return true;
  }

  void drain() noexcept override {
    while (queue_.pop_into(out_)) (void)writer_.write(out_);
  }

  const WriterCounters& counters() const noexcept { return writer_.counters(); }
  std::uint64_t queue_drops() const noexcept {
    return queue_drops_.load(std::memory_order_relaxed);
  }
  Writer<PubSub>& writer() noexcept { return writer_; }

 private:
  Writer<PubSub> writer_;
  PublisherThread& publisher_;
  rt::SpscQueue<Sample, kRtQueueDepth> queue_;
  Sample out_;  // publisher thread only
  std::atomic<std::uint64_t> queue_drops_{0};
};

/// Reader for the real-time thread: Fast DDS's listener thread takes and queues, take() pops.
template <typename PubSub>
class RtReader final : private ReaderSink<typename PubSub::type> {
 public:
  using Sample = typename PubSub::type;

  /// `wakeup` is signalled after every queued sample (the service's event loop waits on it).
  RtReader(Participant& participant, const std::string& topic, TopicClass cls, Wakeup* wakeup)
      : reader_(participant, topic, cls, wakeup, this) {}
  // reader_ is the last member, so it goes first: deleting its DataReader waits for a listener
  // callback in progress (Fast DDS holds the reader's lock through it), while the queue that
  // callback fills still exists. With the reader first among the members, a SensorFrame
  // arriving during exo_impedance's shutdown was queued into a destroyed queue (SIGSEGV in
  // on_data_available, caught with a core dump under scripts/under_noise.sh).
  ~RtReader() override = default;

  /// Real-time safe: the oldest queued sample, false when none.
  bool take(Sample& out) noexcept {
    if (!queue_.pop_into(popped_)) return false;
    out = popped_.sample;
    last_info_ = popped_.info;
    return true;
  }
  /// Real-time safe: drops all but the newest queued sample; false when none.
  bool take_latest(Sample& out) noexcept {
    bool any = false;
    while (take(out)) any = true;
    return any;
  }
  /// Receive information of the sample take() returned last.
  const TakeInfo& last_info() const noexcept { return last_info_; }

  /// Real-time safe: the service refused the sample it took.
  void note_invalid() noexcept { reader_.note_invalid(); }
  const ReaderCounters& counters() const noexcept { return reader_.counters(); }
  bool writer_alive() const noexcept { return reader_.writer_alive(); }
  std::uint64_t queue_drops() const noexcept {
    return queue_drops_.load(std::memory_order_relaxed);
  }

 private:
  struct Item {
    Sample sample;
    TakeInfo info;
  };
  void on_sample(const Sample& sample, const TakeInfo& info) noexcept override {
    // Fast DDS may call listeners from more than one of its threads (one per transport); the
    // queue has one producer, so they take turns here. The real-time side never takes it.
    std::lock_guard<std::mutex> lock(producer_mutex_);
    incoming_.sample = sample;
    incoming_.info = info;
    if (!queue_.push(incoming_)) queue_drops_.fetch_add(1, std::memory_order_relaxed);
  }

  rt::SpscQueue<Item, kRtQueueDepth> queue_;
  std::mutex producer_mutex_;
  Item incoming_;  // listener threads only, under producer_mutex_
  Item popped_;    // real-time thread only
  TakeInfo last_info_;
  std::atomic<std::uint64_t> queue_drops_{0};
  Reader<PubSub> reader_;  // last: its listener uses the members above (see the destructor)
};

}  // namespace exo::dds
