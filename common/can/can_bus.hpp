#pragma once
/// The hardware boundary of the CAN layer (STYLE 7): one interface, two backends.
///
/// `SocketCanBus` (socketcan_bus.hpp) talks to a Linux CAN interface; `VirtualBus`
/// (virtual_bus.hpp) connects processes on one host through shared memory with the same
/// broadcast semantics, for the simulator and the tests. A service cannot tell them apart except
/// through its configuration (bus_factory.hpp).
///
/// Life cycle: `open()` in configure() (not real-time safe: creates sockets or maps memory),
/// `send()` / `receive()` in the loop (real-time safe: no allocation, no exceptions, bounded
/// system calls only), `close()` at shutdown. A bus object is used by one thread at a time;
/// `status()` and `counters()` are cheap copies that the loop publishes in ServiceStatus.

#include <chrono>
#include <cstdint>
#include <string_view>

#include "can/can_error.hpp"
#include "can/can_frame.hpp"
#include "can/result.hpp"

namespace exo::can {

/// Fault confinement state of the bus as this node sees it (ISO 11898-1), plus the local
/// states closed and down.
enum class BusState : std::uint8_t {
  kClosed,        ///< not open
  kErrorActive,   ///< normal operation
  kErrorWarning,  ///< an error counter passed 96: still working, but the bus is unhealthy
  kErrorPassive,  ///< an error counter passed 127: the node may only send passive error flags
  kBusOff,        ///< transmit error counter passed 255: the controller is off the bus
  kDown,          ///< the interface is down or gone; the backend retries with back-off
};

/// Short stable name, e.g. "error_passive".
const char* to_string(BusState state) noexcept;

/// Monotonic counters of one bus object since open(). All are frame or event counts.
struct BusCounters {
  std::uint64_t tx_frames = 0;    ///< frames accepted by send()
  std::uint64_t tx_dropped = 0;   ///< send() calls that failed (queue full, bus-off, down)
  std::uint64_t rx_frames = 0;    ///< frames returned by receive()
  std::uint64_t rx_overruns = 0;  ///< times this reader fell behind and frames were lost
  std::uint64_t rx_lost = 0;      ///< frames lost by those overruns
  std::uint64_t error_frames =
      0;                      ///< error frames seen (SocketCAN) or corrupt frames dropped (virtual)
  std::uint64_t bus_off = 0;  ///< transitions into bus-off
  std::uint64_t error_passive = 0;        ///< transitions into error-passive
  std::uint64_t error_warning = 0;        ///< transitions into error-warning
  std::uint64_t arbitration_lost = 0;     ///< lost-arbitration error frames
  std::uint64_t controller_problems = 0;  ///< controller error frames (overflow, warnings ...)
  std::uint64_t protocol_errors = 0;      ///< protocol violation / bus error / no-ACK error frames
  std::uint64_t down = 0;                 ///< times the interface went down or disappeared
  std::uint64_t reopen_attempts = 0;      ///< reopen attempts after bus-off or interface down
  std::uint64_t reopens = 0;              ///< successful reopens
  std::uint64_t injected_loss = 0;        ///< virtual bus: frames dropped by injected loss
  std::uint64_t injected_corruption = 0;  ///< virtual bus: frames hit by injected bit flips
};

/// Current state of one bus object.
struct BusStatus {
  BusState state = BusState::kClosed;
  std::uint8_t tx_error_counter = 0;  ///< TEC, when the controller reports it
  std::uint8_t rx_error_counter = 0;  ///< REC, when the controller reports it
  bool has_error = false;             ///< a call failed since open(); `last_error` says how
  CanErrc last_error = CanErrc::kIoError;
  int last_errno = 0;  ///< errno of that failure, 0 if it had none
};

/// An acceptance filter: a frame passes when it has the same id format and
/// `(frame.id & mask) == (id & mask)`. Error frames are not subject to filters.
struct CanFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = kMaxStandardId;  ///< 0x7FF (or 0x1FFFFFFF) for an exact match
  bool extended = false;
  bool matches(const CanFrame& frame) const noexcept {
    return frame.is_extended() == extended && (frame.id & mask) == (id & mask);
  }
};

/// A CAN channel: send and receive classic frames.
class CanBus {
 public:
  virtual ~CanBus() = default;
  CanBus() = default;
  CanBus(const CanBus&) = delete;
  CanBus& operator=(const CanBus&) = delete;
  CanBus(CanBus&&) = delete;
  CanBus& operator=(CanBus&&) = delete;

  /// Opens the channel. Not real-time safe. Opening an open bus is a no-op.
  virtual CanStatus open() = 0;
  /// Closes the channel; safe to call twice. Not real-time safe.
  virtual void close() noexcept = 0;
  /// True between a successful open() and close() (also while down and being reopened).
  virtual bool is_open() const noexcept = 0;

  /// Queues one frame without blocking. kWouldBlock / kNoBufferSpace when the transmit queue
  /// is full, kBusOff / kNetworkDown while the bus cannot send. Real-time safe.
  virtual CanStatus send(const CanFrame& frame) noexcept = 0;

  /// Frames sent between hold_wakeups() and release_wakeups() still go out one by one at
  /// once, but receivers blocked in receive() may be woken once, at the release, instead of
  /// once per frame: a node answering a SYNC with several PDOs costs its peer one wake-up.
  /// Nests. A backend whose kernel wakes readers itself (SocketCAN) ignores it. Real-time safe.
  virtual void hold_wakeups() noexcept {}
  virtual void release_wakeups() noexcept {}

  /// Returns the next frame, waiting at most `timeout` (0: do not wait). kTimeout when none
  /// arrived. Error frames are consumed here to update status() and counters(), and are
  /// returned as frames only where the backend's configuration asks for it. Real-time safe.
  virtual Result<CanFrame, CanErrc> receive(std::chrono::nanoseconds timeout) noexcept = 0;

  /// A file descriptor that polls readable when receive() may have a frame, or -1 when the
  /// backend has none (the virtual bus waits on a futex: call receive() with a timeout).
  virtual int poll_fd() const noexcept = 0;

  /// State and error counters. Real-time safe.
  virtual BusStatus status() const noexcept = 0;
  /// Counters since open(). Real-time safe.
  virtual BusCounters counters() const noexcept = 0;
  /// Interface or bus name, for messages.
  virtual std::string_view name() const noexcept = 0;
};

}  // namespace exo::can
