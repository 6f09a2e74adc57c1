#pragma once
/// A CAN bus between processes on one host, in POSIX shared memory, with CAN's semantics:
/// every node sees every frame of the others in one order, never its own; any number of nodes
/// (up to the segment's node slots) attach and leave at any time; a crashed node holds nothing.
///
/// Mechanism
/// ---------
/// The bus `<name>` is the shared-memory segment `/dev/shm/exo_vbus_<name>`:
///
///   header | node table [max_nodes] | global ring [capacity] | staging rings [max_nodes][capacity]
///
/// - A node claims a free entry of the node table with a compare-and-swap of its pid (an entry
///   whose pid no longer exists is reclaimed the same way); the entry index is its node id.
/// - Sending is lock-free and never blocks. The node copies the frame (and its CLOCK_MONOTONIC
///   send time) into its own staging ring, which only it writes, under a per-slot sequence
///   counter (a seqlock made of relaxed atomics). It then publishes one 64-bit word
///   `(global tag, node id, staging index)` into the global ring slot at the write index with a
///   compare-and-swap, and advances the write index with another; any node that finds the slot
///   already taken advances the index for it ("helping"). So there is no reserved-but-unwritten
///   slot: a node killed at any instruction has either published its frame or not, and nobody
///   waits for it. Publication order in the global ring is the bus order every node sees.
/// - Each node reads with its own cursor. A slot whose tag is newer than the cursor expects
///   means the writers lapped this reader: it counts an overrun and the frames lost, and jumps
///   ahead. Writers never wait for readers.
/// - Wake-ups: after publishing, a writer increments a 32-bit futex word and, if any reader is
///   waiting (a counter in the header), wakes them with FUTEX_WAKE. Readers block in FUTEX_WAIT
///   with a timeout, so receive latency is one futex wake-up (tens of microseconds), no polling.
///   Between hold_wakeups() and release_wakeups() the FUTEX_WAKE waits for the release, so a
///   burst (RPDOs + SYNC, or the PDOs answering a SYNC) costs each sleeping reader one wake-up.
///
/// Injected faults (per receiving node, seeded RNG, for tests and the simulator)
/// - loss: a frame is not delivered to this node (counted in injected_loss);
/// - delay: delivered `delay + uniform[0, jitter]` after it was sent, never before an earlier
///   frame (CAN keeps order);
/// - corruption: a CAN controller discards a frame whose CRC fails, so in mode `drop` a
///   corrupted frame is not delivered and counted in error_frames and injected_corruption
///   (and delivered as a protocol error frame if `receive_error_frames`); in mode `deliver` one
///   random data bit is flipped and the frame delivered, modelling an undetected error to test
///   the plausibility checks above the bus (frames without data bytes are dropped instead).
///
/// Bit-time model (`bitrate_bps` > 0, the same for every node of the bus)
/// Each receiver runs the same deterministic arbitration over the frames in bus order: a frame
/// is pending from its send time; whenever the simulated bus is free, the pending frame with
/// the lowest arbitration key (bit_timing.hpp: lowest id, data before remote, standard before
/// extended) wins and holds the bus for its worst-case stuffed length; it is delivered at the
/// end of that time (plus any injected delay). So frames queued together come lowest id first,
/// and a schedule that does not fit the period on a real bus does not fit it here either.
/// Limits: a node's arbitration starts with the bus idle when it attaches, and a sender
/// pre-empted for longer than a frame time between taking its send time and publishing is
/// treated as having queued the frame late (receivers may then disagree about that frame's
/// slot). Error frames and retransmissions are not modelled.
///
/// Received frames carry `timestamp_ns` = the simulated end of frame (or send time plus
/// injected delay) converted to CLOCK_REALTIME, like a controller's receive stamp.
///
/// The segment outlives its nodes (a bus does not vanish when a node leaves);
/// `VirtualBus::unlink()` removes it. A VirtualBus object must not be used across fork():
/// attach a new one in the child. Real-time safety: open()/close() are not; send() and
/// receive() are (no allocation, no locks; system calls only futex and clock_gettime).

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "can/can_bus.hpp"
#include "config/config.hpp"

namespace exo::can {

/// What injected corruption does (see the header comment).
enum class CorruptionMode : std::uint8_t { kDrop, kDeliver };

/// Settings of one node of a virtual bus.
struct VirtualBusConfig {
  std::string name;                        ///< bus name: [A-Za-z0-9_.-], 1..64 characters
  std::uint32_t ring_capacity = 4096;      ///< frames; power of two 16..2^24; a new segment's size
  std::uint32_t max_nodes = 16;            ///< node slots of a new segment, 1..255
  std::uint32_t bitrate_bps = 0;           ///< bit-time model at this rate; 0 = off (bus-wide)
  std::uint32_t rx_queue_capacity = 1024;  ///< frames this node holds between ring and caller
  double loss_probability = 0.0;           ///< [0, 1]
  double corruption_probability = 0.0;     ///< [0, 1]
  CorruptionMode corruption_mode = CorruptionMode::kDrop;
  std::int64_t delay_ns = 0;          ///< fixed delivery delay [ns]
  std::int64_t jitter_ns = 0;         ///< plus uniform [0, jitter] [ns]
  std::uint64_t seed = 1;             ///< RNG seed of the injected faults
  bool receive_error_frames = false;  ///< deliver injected CRC errors as error frames
  std::vector<CanFilter> filters;     ///< receive only these (empty: everything)

  /// Keys: name, ring_capacity, max_nodes, bitrate_bps, rx_queue_capacity, loss_probability,
  /// corruption_probability, corruption_mode (drop|deliver), delay_us, jitter_us, seed,
  /// receive_error_frames, filters [{id, mask, extended}]. Throws ConfigError.
  static VirtualBusConfig from_config(const config::Node& node);
};

/// One node attached to a virtual bus.
class VirtualBus final : public CanBus {
 public:
  explicit VirtualBus(VirtualBusConfig config);
  ~VirtualBus() override;
  VirtualBus(const VirtualBus&) = delete;
  VirtualBus& operator=(const VirtualBus&) = delete;
  VirtualBus(VirtualBus&&) = delete;
  VirtualBus& operator=(VirtualBus&&) = delete;

  CanStatus open() override;
  void close() noexcept override;
  bool is_open() const noexcept override { return base_ != nullptr; }
  CanStatus send(const CanFrame& frame) noexcept override;
  void hold_wakeups() noexcept override { ++wake_hold_depth_; }
  void release_wakeups() noexcept override;
  Result<CanFrame, CanErrc> receive(std::chrono::nanoseconds timeout) noexcept override;
  int poll_fd() const noexcept override { return -1; }
  BusStatus status() const noexcept override { return status_; }
  BusCounters counters() const noexcept override { return counters_; }
  std::string_view name() const noexcept override { return config_.name; }

  /// This node's id on the bus (its node-table entry), valid while open.
  std::uint32_t node_id() const noexcept { return node_; }
  /// Ring capacity of the segment (which may differ from the config if the segment existed).
  std::uint32_t ring_capacity() const noexcept { return capacity_; }
  /// Path of the segment under /dev/shm.
  static std::string segment_path(std::string_view bus_name);
  /// Removes the segment of a bus; nodes still attached keep working on the old one.
  static void unlink(std::string_view bus_name) noexcept;

 private:
  struct Pending {
    CanFrame frame;
    std::int64_t ready_ns = 0;  // monotonic: send time (model) or delivery time (queue)
    std::uint64_t seq = 0;      // bus order
    std::uint32_t key = 0;      // arbitration key
    std::uint32_t bits = 0;     // worst-case length on the wire
    bool deliver = false;       // not our own, passes the filters
  };

  void ingest() noexcept;
  void accept(const CanFrame& frame, std::uint32_t sender, std::uint64_t seq) noexcept;
  void wake_readers() noexcept;
  void advance_model(std::int64_t now_ns) noexcept;
  void enqueue(CanFrame frame, std::int64_t sent_or_end_ns) noexcept;
  bool passes_filters(const CanFrame& frame) const noexcept;
  std::uint64_t next_random() noexcept;
  double uniform01() noexcept;
  void fail(CanErrc errc, int err) noexcept;

  int wake_hold_depth_ = 0;    // > 0: send() defers FUTEX_WAKE to release_wakeups()
  bool wake_pending_ = false;  // a frame was published while held
  VirtualBusConfig config_;
  BusStatus status_;
  BusCounters counters_;

  // Mapping.
  int fd_ = -1;
  unsigned char* base_ = nullptr;
  std::size_t size_ = 0;
  std::uint32_t capacity_ = 0;
  std::uint32_t max_nodes_ = 0;
  std::uint32_t bitrate_bps_ = 0;
  std::uint32_t node_ = 0;
  std::uint64_t local_write_ = 0;  // our next staging sequence number
  std::uint64_t cursor_ = 0;       // next global index to read

  // Receive side, sized in open().
  std::vector<Pending> arbitration_;  // bit-time model: sent, not yet on the wire (unordered)
  std::size_t arbitration_count_ = 0;
  std::vector<Pending> queue_;  // ring buffer: due for delivery, in order
  std::size_t queue_head_ = 0;
  std::size_t queue_count_ = 0;
  std::int64_t bus_free_ns_ = 0;  // bit-time model: simulated bus idle from
  std::int64_t last_due_ns_ = 0;  // keeps delivery in order under jitter
  std::uint64_t rng_ = 0;
  std::int64_t realtime_offset_ns_ = 0;  // CLOCK_REALTIME - CLOCK_MONOTONIC
};

}  // namespace exo::can
