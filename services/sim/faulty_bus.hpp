#pragma once
/// The bus faults of exo_sim's fault schedule (`frame_loss`, `corrupt_burst`), as a decorator
/// between the simulated CAN nodes (io::DeviceEmulator) and their bus: the nodes and the
/// physics do not know about it, exo_can_io sees only what a faulty bus would deliver.
///
///  - Loss: each frame the nodes send (direction kSend), each frame they would receive
///    (kReceive: the master's SYNC, RPDOs and NMT never reach any node), or both (kBoth) is
///    dropped with probability `rate`, until a given time. A dropped frame is reported sent to
///    the node (a frame destroyed on the wire does not fail the sender's driver).
///  - Corruption: the next `count` frames the nodes send go out damaged, in one of two ways:
///    kDlc changes the data length code (8 bytes become 7, shorter frames get one random byte
///    more), which every decoder rejects (every PDO and CANopen message has a fixed length);
///    kPayload replaces the data bytes by random ones with the length kept, which only a
///    plausibility range of the frame map (min/max) can reject. A real bus's CRC discards bit
///    errors on the wire; a damaged frame that reaches the software is a faulty sender, which
///    is what this models.
/// The random numbers come from a seeded sim::Rng: a run is reproducible from the seed.
/// Counted in fault_counters() and in counters().injected_loss / injected_corruption.
///
/// Real-time safety: the constructor is not; every other member is (no allocation, no lock,
/// no exception; clock_gettime only while a loss with an end time is active).

#include <cstdint>
#include <memory>

#include "can/can_bus.hpp"
#include "sim/rng.hpp"

namespace exo::sim_service {

/// Which frames a loss applies to, seen from the simulated nodes.
enum class LossDirection : std::uint8_t { kBoth, kSend, kReceive };
/// How a corrupted frame is damaged (see the file comment).
enum class Corruption : std::uint8_t { kDlc, kPayload };

const char* to_string(LossDirection d) noexcept;
const char* to_string(Corruption c) noexcept;

/// Frames hit by the injected faults since construction.
struct FaultyBusCounters {
  std::uint64_t dropped_sent = 0;      ///< frames of the nodes that never reached the bus
  std::uint64_t dropped_received = 0;  ///< frames on the bus that never reached the nodes
  std::uint64_t corrupted = 0;         ///< frames of the nodes sent damaged
};

class FaultyBus final : public can::CanBus {
 public:
  /// Wraps `inner` (open or not; open()/close() are passed on). `seed` seeds the RNG.
  /// Not real-time safe.
  FaultyBus(std::unique_ptr<can::CanBus> inner, std::uint64_t seed);
  ~FaultyBus() override = default;
  FaultyBus(const FaultyBus&) = delete;
  FaultyBus& operator=(const FaultyBus&) = delete;
  FaultyBus(FaultyBus&&) = delete;
  FaultyBus& operator=(FaultyBus&&) = delete;

  /// From now on drops frames with probability `rate` (clamped to [0, 1]) in `direction`, until
  /// `until_ns` (CLOCK_MONOTONIC; 0: no end). Replaces the loss set before; rate 0 ends it.
  /// Real-time safe.
  void set_loss(double rate, LossDirection direction, std::int64_t until_ns) noexcept;
  /// The next `count` frames sent (after the loss, i.e. frames that reach the bus) go out
  /// damaged by `how`; adds to a burst in progress, which then continues with `how`.
  /// Real-time safe.
  void corrupt_next(std::uint32_t count, Corruption how) noexcept;

  /// True while a loss is set and has not ended (as of the last send/receive). Real-time safe.
  bool loss_active() const noexcept { return rate_ > 0.0; }
  /// Frames of the current burst still to be damaged. Real-time safe.
  std::uint32_t corruption_pending() const noexcept { return corrupt_left_; }
  const FaultyBusCounters& fault_counters() const noexcept { return fault_counters_; }

  can::CanStatus open() override { return inner_->open(); }
  void close() noexcept override { inner_->close(); }
  bool is_open() const noexcept override { return inner_->is_open(); }
  can::CanStatus send(const can::CanFrame& frame) noexcept override;
  void hold_wakeups() noexcept override { inner_->hold_wakeups(); }
  void release_wakeups() noexcept override { inner_->release_wakeups(); }
  can::Result<can::CanFrame, can::CanErrc> receive(
      std::chrono::nanoseconds timeout) noexcept override;
  int poll_fd() const noexcept override { return inner_->poll_fd(); }
  can::BusStatus status() const noexcept override { return inner_->status(); }
  /// The inner bus's counters, with this decorator's drops in injected_loss and its damaged
  /// frames in injected_corruption.
  can::BusCounters counters() const noexcept override;
  std::string_view name() const noexcept override { return inner_->name(); }

 private:
  /// Whether to drop one frame travelling in `direction` now (ends an expired loss).
  bool drop(LossDirection direction) noexcept;
  void damage(can::CanFrame& frame) noexcept;

  std::unique_ptr<can::CanBus> inner_;
  sim::Rng rng_;
  double rate_ = 0.0;
  LossDirection direction_ = LossDirection::kBoth;
  std::int64_t until_ns_ = 0;
  std::uint32_t corrupt_left_ = 0;
  Corruption how_ = Corruption::kDlc;
  FaultyBusCounters fault_counters_;
};

}  // namespace exo::sim_service
