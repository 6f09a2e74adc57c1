#include "can/virtual_bus.hpp"

#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <chrono>
#include <cstdio>
#include <thread>
#include <vector>

#include "alloc_counter.hpp"
#include "can/bit_timing.hpp"
#include "test_util.hpp"

namespace exo::can {
namespace {

using namespace std::chrono_literals;
using test::UniqueBus;

// A frame that carries its sequence number in bytes 0-3 (and 4 filler bytes).
CanFrame numbered(std::uint32_t id, std::uint32_t seq, std::uint8_t dlc = 8) {
  CanFrame f;
  f.id = id;
  f.dlc = dlc;
  std::memcpy(f.data.data(), &seq, sizeof seq);
  f.data[4] = 0xA5;
  return f;
}
std::uint32_t seq_of(const CanFrame& f) {
  std::uint32_t s = 0;
  std::memcpy(&s, f.data.data(), sizeof s);
  return s;
}

std::int64_t now_ns(clockid_t clock = CLOCK_MONOTONIC) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// Receives until `timeout` passes without a frame.
std::vector<CanFrame> drain(VirtualBus& bus, std::chrono::nanoseconds quiet = 20ms) {
  std::vector<CanFrame> out;
  while (auto f = bus.receive(quiet)) out.push_back(*f);
  return out;
}

// Waits for a child; kills it after `timeout`. Returns its exit code, or -1 if it did not
// exit normally (killed by a signal or by us).
int wait_child(pid_t pid, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  int status = 0;
  while (true) {
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      return -1;
    }
    std::this_thread::sleep_for(5ms);
  }
}

struct Pipe {
  int fd[2] = {-1, -1};
  Pipe() { EXPECT_EQ(::pipe(fd), 0); }
  Pipe(const Pipe&) = delete;
  Pipe& operator=(const Pipe&) = delete;
  Pipe(Pipe&&) = delete;
  Pipe& operator=(Pipe&&) = delete;
  ~Pipe() {
    for (int f : fd) {
      if (f >= 0) ::close(f);
    }
  }
  bool put(char c = 'x') const { return ::write(fd[1], &c, 1) == 1; }
  // Waits at most `timeout` for a byte, so a child that died early fails the test instead of
  // hanging it.
  bool get(std::chrono::milliseconds timeout = 20s) const {
    pollfd p{fd[0], POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(timeout.count())) != 1) return false;
    char c = 0;
    return ::read(fd[0], &c, 1) == 1;
  }
};

TEST(VirtualBus, DeliversToOthersButNotToTheSender) {
  UniqueBus bus("basic");
  VirtualBus a(bus.config());
  VirtualBus b(bus.config());
  ASSERT_TRUE(a.open());
  ASSERT_TRUE(b.open());
  EXPECT_NE(a.node_id(), b.node_id());
  ASSERT_TRUE(a.send(numbered(0x181, 7)));
  const auto f = b.receive(100ms);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->id, 0x181U);
  EXPECT_EQ(seq_of(*f), 7U);
  EXPECT_GT(f->timestamp_ns, 1'600'000'000'000'000'000);  // CLOCK_REALTIME
  const auto own = a.receive(20ms);
  ASSERT_FALSE(own);
  EXPECT_EQ(own.error(), CanErrc::kTimeout);
  EXPECT_EQ(a.counters().tx_frames, 1U);
  EXPECT_EQ(b.counters().rx_frames, 1U);
  EXPECT_EQ(a.status().state, BusState::kErrorActive);
}

// A burst sent with held wake-ups is visible at once to a reader that looks, but wakes a
// sleeping reader only at the release (nested holds: at the outermost); without a hold the
// sleeper wakes at the first frame.
TEST(VirtualBus, HeldWakeupsWakeASleepingReaderOnceAtTheRelease) {
  UniqueBus bus("hold");
  VirtualBus writer(bus.config());
  VirtualBus sleeper(bus.config());
  VirtualBus looker(bus.config());
  ASSERT_TRUE(writer.open());
  ASSERT_TRUE(sleeper.open());
  ASSERT_TRUE(looker.open());

  std::atomic<std::int64_t> woke_ns{0};
  std::vector<CanFrame> got;
  std::thread reader([&] {
    auto f = sleeper.receive(5s);
    woke_ns = now_ns();
    if (f) got.push_back(*f);
    while (auto g = sleeper.receive(0ns)) got.push_back(*g);
  });
  std::this_thread::sleep_for(100ms);  // the reader is asleep in FUTEX_WAIT by now
  writer.hold_wakeups();
  writer.hold_wakeups();
  for (std::uint32_t i = 0; i < 3; ++i) ASSERT_TRUE(writer.send(numbered(0x181, i)));
  // Published already: a reader that looks finds all three.
  std::vector<CanFrame> seen;
  while (auto f = looker.receive(0ns)) seen.push_back(*f);
  EXPECT_EQ(seen.size(), 3U);
  std::this_thread::sleep_for(150ms);
  writer.release_wakeups();  // inner: still held
  std::this_thread::sleep_for(150ms);
  const std::int64_t released_ns = now_ns();
  writer.release_wakeups();
  reader.join();
  EXPECT_GE(woke_ns.load(), released_ns) << "woken before the outermost release";
  EXPECT_LT(woke_ns.load() - released_ns, 1'000'000'000) << "not woken by the release";
  ASSERT_EQ(got.size(), 3U);
  for (std::uint32_t i = 0; i < 3; ++i) EXPECT_EQ(seq_of(got[i]), i);

  // No hold: the sleeper wakes at the frame, long before its timeout.
  std::thread again([&] {
    const std::int64_t t0 = now_ns();
    auto f = sleeper.receive(5s);
    woke_ns = now_ns() - t0;
    EXPECT_TRUE(f);
  });
  std::this_thread::sleep_for(100ms);
  ASSERT_TRUE(writer.send(numbered(0x181, 9)));
  again.join();
  EXPECT_LT(woke_ns.load(), 2'000'000'000);
}

TEST(VirtualBus, RejectsInvalidFramesAndClosedUse) {
  UniqueBus bus("invalid");
  VirtualBus a(bus.config());
  EXPECT_EQ(a.send(numbered(1, 1)).error(), CanErrc::kNotOpen);
  EXPECT_EQ(a.receive(0ns).error(), CanErrc::kNotOpen);
  ASSERT_TRUE(a.open());
  CanFrame bad = numbered(0x800, 1);
  EXPECT_EQ(a.send(bad).error(), CanErrc::kInvalidArgument);
  CanFrame err = numbered(0x10, 1);
  err.flags = CanFrame::kError;
  EXPECT_EQ(a.send(err).error(), CanErrc::kInvalidArgument);
  EXPECT_EQ(a.counters().tx_dropped, 2U);
  a.close();
  EXPECT_FALSE(a.is_open());
  EXPECT_EQ(a.status().state, BusState::kClosed);
}

TEST(VirtualBus, RejectsBadNames) {
  VirtualBusConfig c;
  c.name = "../etc";
  VirtualBus a(c);
  EXPECT_EQ(a.open().error(), CanErrc::kInvalidArgument);
}

TEST(VirtualBus, ExtendedRemoteAndEmptyFramesPassUnchanged) {
  UniqueBus bus("kinds");
  VirtualBus a(bus.config());
  VirtualBus b(bus.config());
  ASSERT_TRUE(a.open());
  ASSERT_TRUE(b.open());
  const std::array<CanFrame, 3> sent = {
      CanFrame::data_frame(0x1ABCDEF0, std::array<std::uint8_t, 3>{1, 2, 3}, true),
      CanFrame::remote_frame(0x123, 4), CanFrame::data_frame(0x080, {})};
  for (const CanFrame& f : sent) ASSERT_TRUE(a.send(f));
  for (const CanFrame& f : sent) {
    const auto r = b.receive(100ms);
    ASSERT_TRUE(r);
    EXPECT_TRUE(same_frame(*r, f));
  }
}

TEST(VirtualBus, FiltersSelectWhatANodeReceives) {
  UniqueBus bus("filters");
  VirtualBusConfig rc = bus.config();
  rc.filters = {CanFilter{0x181, 0x7FF, false}, CanFilter{0x700, 0x780, false}};
  VirtualBus rx(rc);
  VirtualBus tx(bus.config());
  ASSERT_TRUE(rx.open());
  ASSERT_TRUE(tx.open());
  ASSERT_TRUE(tx.send(numbered(0x182, 0)));
  ASSERT_TRUE(tx.send(CanFrame::data_frame(0x181, {}, true)));  // extended: other format
  ASSERT_TRUE(tx.send(numbered(0x181, 1)));
  ASSERT_TRUE(tx.send(numbered(0x705, 2, 1)));
  const auto got = drain(rx);
  ASSERT_EQ(got.size(), 2U);
  EXPECT_EQ(got[0].id, 0x181U);
  EXPECT_EQ(got[1].id, 0x705U);
}

// The acceptance test of the issue: three real processes on one bus; each sees every frame of
// the other two, in the order each sent them, and none of its own. A fourth node (this
// process) sees all of them.
TEST(VirtualBus, ThreeProcessesSeeEveryFrameOfTheOthersInOrderAndNoneOfTheirOwn) {
  UniqueBus bus("three");
  constexpr int kNodes = 3;
  constexpr std::uint32_t kFrames = 2000;
  VirtualBusConfig cfg = bus.config();
  cfg.ring_capacity = 16384;
  VirtualBus listener(cfg);
  ASSERT_TRUE(listener.open());

  Pipe ready;
  Pipe go;
  std::array<pid_t, kNodes> pids{};
  for (int me = 0; me < kNodes; ++me) {
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      // Child: no gtest here; the exit code says what went wrong.
      VirtualBus node(cfg);
      if (!node.open()) ::_exit(10);
      if (!ready.put() || !go.get()) ::_exit(11);
      std::array<std::uint32_t, kNodes> next{};
      std::uint32_t received = 0;
      const auto take = [&](const CanFrame& f) -> int {
        const std::uint32_t sender = f.id - 0x100;
        if (sender >= kNodes) return 12;
        if (static_cast<int>(sender) == me) return 13;  // saw its own frame
        if (seq_of(f) != next[sender]) return 14;       // lost or out of order
        ++next[sender];
        ++received;
        return 0;
      };
      for (std::uint32_t i = 0; i < kFrames; ++i) {
        if (!node.send(numbered(0x100 + static_cast<std::uint32_t>(me), i))) ::_exit(15);
        while (auto f = node.receive(0ns)) {
          if (int rc = take(*f)) ::_exit(rc);
        }
      }
      const auto deadline = std::chrono::steady_clock::now() + 30s;
      while (received < 2 * kFrames && std::chrono::steady_clock::now() < deadline) {
        if (auto f = node.receive(100ms)) {
          if (int rc = take(*f)) ::_exit(rc);
        }
      }
      if (received != 2 * kFrames) ::_exit(16);
      if (node.counters().rx_overruns != 0) ::_exit(17);
      ::_exit(0);
    }
    pids[static_cast<std::size_t>(me)] = pid;
  }
  for (int i = 0; i < kNodes; ++i) ASSERT_TRUE(ready.get());
  for (int i = 0; i < kNodes; ++i) ASSERT_TRUE(go.put());

  std::array<std::uint32_t, kNodes> next{};
  std::uint32_t total = 0;
  bool in_order = true;
  const auto deadline = std::chrono::steady_clock::now() + 40s;
  while (total < kNodes * kFrames && std::chrono::steady_clock::now() < deadline) {
    const auto f = listener.receive(100ms);
    if (!f) continue;
    const std::uint32_t sender = f->id - 0x100;
    ASSERT_LT(sender, static_cast<std::uint32_t>(kNodes));
    in_order = in_order && seq_of(*f) == next[sender];
    ++next[sender];
    ++total;
  }
  for (int me = 0; me < kNodes; ++me) {
    EXPECT_EQ(wait_child(pids[static_cast<std::size_t>(me)], 60s), 0)
        << "node " << me << " (10 open, 13 saw its own frame, 14 lost or out of order, "
        << "16 missing frames, 17 overrun)";
  }
  EXPECT_EQ(total, kNodes * kFrames);
  EXPECT_TRUE(in_order);
  EXPECT_EQ(listener.counters().rx_overruns, 0U);
}

TEST(VirtualBus, SlowReaderReportsOverrunAndWritersNeverBlock) {
  UniqueBus bus("overrun");
  VirtualBusConfig cfg = bus.config();
  cfg.ring_capacity = 64;
  VirtualBus slow(cfg);
  VirtualBus fast(cfg);
  ASSERT_TRUE(slow.open());
  ASSERT_TRUE(fast.open());
  constexpr std::uint32_t kFrames = 500;
  for (std::uint32_t i = 0; i < kFrames; ++i) ASSERT_TRUE(fast.send(numbered(0x200, i)));
  const auto got = drain(slow);
  const BusCounters c = slow.counters();
  EXPECT_GE(c.rx_overruns, 1U);
  EXPECT_EQ(got.size() + c.rx_lost, kFrames);
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(seq_of(got.back()), kFrames - 1);
  for (std::size_t i = 1; i < got.size(); ++i) EXPECT_EQ(seq_of(got[i]), seq_of(got[i - 1]) + 1);
  EXPECT_EQ(fast.counters().tx_dropped, 0U);
}

TEST(VirtualBus, InjectedLossIsCountedAndOrderKept) {
  UniqueBus bus("loss");
  VirtualBusConfig rc = bus.config();
  rc.loss_probability = 0.25;
  rc.seed = 42;
  VirtualBus rx(rc);
  VirtualBus tx(bus.config());
  ASSERT_TRUE(rx.open());
  ASSERT_TRUE(tx.open());
  constexpr std::uint32_t kFrames = 2000;
  for (std::uint32_t i = 0; i < kFrames; ++i) ASSERT_TRUE(tx.send(numbered(0x300, i)));
  const auto got = drain(rx);
  const std::uint64_t lost = rx.counters().injected_loss;
  EXPECT_EQ(got.size() + lost, kFrames);
  EXPECT_GT(lost, 400U);  // expected 500, sd ~19
  EXPECT_LT(lost, 600U);
  for (std::size_t i = 1; i < got.size(); ++i) EXPECT_GT(seq_of(got[i]), seq_of(got[i - 1]));
  EXPECT_EQ(rx.counters().rx_lost, 0U);
}

TEST(VirtualBus, CorruptedFramesAreDroppedAsACrcErrorWould) {
  UniqueBus bus("corrupt");
  VirtualBusConfig rc = bus.config();
  rc.corruption_probability = 0.2;
  rc.seed = 3;
  VirtualBus rx(rc);
  VirtualBusConfig ec = rc;
  ec.receive_error_frames = true;
  VirtualBus reporting(ec);
  VirtualBus tx(bus.config());
  ASSERT_TRUE(rx.open());
  ASSERT_TRUE(reporting.open());
  ASSERT_TRUE(tx.open());
  constexpr std::uint32_t kFrames = 1000;
  for (std::uint32_t i = 0; i < kFrames; ++i) ASSERT_TRUE(tx.send(numbered(0x400, i)));
  const auto got = drain(rx);
  const BusCounters c = rx.counters();
  EXPECT_GT(c.injected_corruption, 100U);
  EXPECT_EQ(c.error_frames, c.injected_corruption);
  EXPECT_EQ(got.size() + c.injected_corruption, kFrames);
  for (const CanFrame& f : got) EXPECT_TRUE(same_frame(f, numbered(0x400, seq_of(f))));

  const auto reported = drain(reporting);
  EXPECT_EQ(reported.size(), kFrames);  // same seed: the same frames, now as error frames
  const auto errors = std::count_if(reported.begin(), reported.end(),
                                    [](const CanFrame& f) { return f.is_error(); });
  EXPECT_EQ(static_cast<std::uint64_t>(errors), reporting.counters().injected_corruption);
}

TEST(VirtualBus, CorruptionInDeliverModeFlipsExactlyOneDataBit) {
  UniqueBus bus("flip");
  VirtualBusConfig rc = bus.config();
  rc.corruption_probability = 1.0;
  rc.corruption_mode = CorruptionMode::kDeliver;
  VirtualBus rx(rc);
  VirtualBus tx(bus.config());
  ASSERT_TRUE(rx.open());
  ASSERT_TRUE(tx.open());
  for (std::uint32_t i = 0; i < 200; ++i) ASSERT_TRUE(tx.send(numbered(0x400, i)));
  ASSERT_TRUE(tx.send(CanFrame::data_frame(0x080, {})));  // no data bits: dropped instead
  const auto got = drain(rx);
  ASSERT_EQ(got.size(), 200U);
  for (std::uint32_t i = 0; i < got.size(); ++i) {
    const CanFrame original = numbered(0x400, i);
    int flipped = 0;
    for (std::size_t b = 0; b < 8; ++b)
      flipped += std::popcount(static_cast<unsigned>(got[i].data[b] ^ original.data[b]));
    EXPECT_EQ(flipped, 1) << i;
  }
  EXPECT_EQ(rx.counters().injected_corruption, 201U);
  EXPECT_EQ(rx.counters().error_frames, 1U);
}

TEST(VirtualBus, InjectedDelayHoldsFramesBack) {
  UniqueBus bus("delay");
  VirtualBusConfig rc = bus.config();
  rc.delay_ns = 50'000'000;  // long enough that the first receive(0) cannot be late
  VirtualBus rx(rc);
  VirtualBus tx(bus.config());
  ASSERT_TRUE(rx.open());
  ASSERT_TRUE(tx.open());
  const std::int64_t sent_rt = now_ns(CLOCK_REALTIME);
  const std::int64_t t0 = now_ns();
  ASSERT_TRUE(tx.send(numbered(0x181, 1)));
  EXPECT_EQ(rx.receive(0ns).error(), CanErrc::kTimeout);
  const auto f = rx.receive(200ms);
  ASSERT_TRUE(f);
  EXPECT_GE(now_ns() - t0, 50'000'000);
  EXPECT_GE(f->timestamp_ns - sent_rt, 49'900'000);
}

TEST(VirtualBus, JitterNeverReordersFrames) {
  UniqueBus bus("jitter");
  VirtualBusConfig rc = bus.config();
  rc.jitter_ns = 3'000'000;
  rc.seed = 9;
  VirtualBus rx(rc);
  VirtualBus tx(bus.config());
  ASSERT_TRUE(rx.open());
  ASSERT_TRUE(tx.open());
  for (std::uint32_t i = 0; i < 300; ++i) ASSERT_TRUE(tx.send(numbered(0x181, i)));
  const auto got = drain(rx, 50ms);
  ASSERT_EQ(got.size(), 300U);
  for (std::uint32_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(seq_of(got[i]), i);
    if (i > 0) {
      EXPECT_GE(got[i].timestamp_ns, got[i - 1].timestamp_ns);  // and in time order
    }
  }
}

// A node killed with SIGKILL while waiting in receive() and one killed while sending leave
// the bus working: the dead node's slot is reclaimed, and what the killed sender published
// is a gap-free prefix of what it sent (there is no reserved-but-unwritten slot to wait for).
TEST(VirtualBus, SurvivesNodesKilledMidReceiveAndMidSend) {
  UniqueBus bus("crash");
  VirtualBusConfig cfg = bus.config();
  cfg.max_nodes = 2;             // this node plus one: the others must reuse a dead node's slot
  cfg.ring_capacity = 1U << 16;  // room for everything the killed sender manages to send
  VirtualBus a(cfg);
  ASSERT_TRUE(a.open());

  {  // killed while blocked in receive()
    Pipe ready;
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      VirtualBus b(cfg);
      if (!b.open() || !ready.put()) ::_exit(10);
      (void)b.receive(30s);
      ::_exit(0);
    }
    ASSERT_TRUE(ready.get());
    std::this_thread::sleep_for(50ms);
    ::kill(pid, SIGKILL);
    EXPECT_EQ(wait_child(pid, 10s), -1);
  }
  {  // killed while sending, at whatever instruction it happens to be
    Pipe ready;
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      VirtualBus b(cfg);
      if (!b.open() || !ready.put()) ::_exit(10);
      for (std::uint32_t i = 0;; ++i) {
        (void)b.send(numbered(0x222, i));
        if (i % 16 == 15) std::this_thread::sleep_for(10us);  // stay within the ring
      }
    }
    ASSERT_TRUE(ready.get());
    std::this_thread::sleep_for(20ms);
    ::kill(pid, SIGKILL);
    EXPECT_EQ(wait_child(pid, 10s), -1);
  }
  const std::vector<CanFrame> got = drain(a);
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(a.counters().rx_overruns, 0U);
  for (std::uint32_t i = 0; i < got.size(); ++i) {
    ASSERT_EQ(seq_of(got[i]), i) << "gap in what the killed node published";
  }

  VirtualBus c(cfg);
  ASSERT_TRUE(c.open()) << "the dead nodes' slot was not reclaimed";
  for (std::uint32_t i = 0; i < 100; ++i) ASSERT_TRUE(a.send(numbered(0x181, i)));
  const auto after = drain(c);
  ASSERT_EQ(after.size(), 100U);
  for (std::uint32_t i = 0; i < after.size(); ++i) EXPECT_EQ(seq_of(after[i]), i);

  VirtualBus full(cfg);
  EXPECT_EQ(full.open().error(), CanErrc::kBusFull);  // both slots held by live nodes
}

// ---- bit-time model ----

// At 125 kbit/s a bit is 8 us: SYNC 55 bits = 440 us, an 8-byte frame 135 bits = 1080 us.
constexpr std::uint32_t kSlowBitrate = 125'000;
constexpr std::int64_t kEightByteNs = 1'080'000;
constexpr std::int64_t kSyncNs = 440'000;

// The model's times come from the send time stamps, not from when a test thread happens to
// run. What the tests need is that a burst of sends lands while the simulated bus is still
// busy; on a loaded machine a burst can be pre-empted for longer than that, so a test whose
// burst took too long is repeated rather than judged.
constexpr int kAttempts = 5;

TEST(VirtualBusBitTime, FramesQueuedTogetherGoLowestIdFirstEachHoldingTheBus) {
  for (int attempt = 0; attempt < kAttempts; ++attempt) {
    UniqueBus bus("arbitration");
    VirtualBusConfig cfg = bus.config();
    cfg.bitrate_bps = kSlowBitrate;
    VirtualBus rx(cfg);
    VirtualBus tx(cfg);
    ASSERT_TRUE(rx.open());
    ASSERT_TRUE(tx.open());
    // 0x500 takes the idle bus; the other three queue behind it and arbitrate when it ends.
    const std::int64_t t0 = now_ns();
    for (std::uint32_t id : {0x500U, 0x300U, 0x100U, 0x200U})
      ASSERT_TRUE(tx.send(numbered(id, id)));
    const bool burst_in_time = now_ns() - t0 < kEightByteNs / 2;
    std::vector<CanFrame> got;
    for (int i = 0; i < 4; ++i) {
      auto f = rx.receive(100ms);
      ASSERT_TRUE(f);
      got.push_back(*f);
    }
    if (!burst_in_time) continue;
    EXPECT_EQ(got[0].id, 0x500U);
    EXPECT_EQ(got[1].id, 0x100U);
    EXPECT_EQ(got[2].id, 0x200U);
    EXPECT_EQ(got[3].id, 0x300U);
    for (std::size_t i = 1; i < got.size(); ++i) {
      // Back to back: each end of frame exactly one frame time after the previous one (the
      // stamps are converted to CLOCK_REALTIME at slightly different moments: allow 5 us).
      EXPECT_NEAR(static_cast<double>(got[i].timestamp_ns - got[i - 1].timestamp_ns),
                  static_cast<double>(kEightByteNs), 5'000.0);
    }
    return;
  }
  GTEST_SKIP() << "every burst of sends was pre-empted for longer than a frame time";
}

// One cycle of a 125 Hz loop on a 125 kbit/s bus (period 8000 us): SYNC, then n 8-byte TPDOs
// all queued at once. Three high-priority frames (ids 1..3) hold the bus first so that the
// SYNC and the TPDOs are all queued before the SYNC starts. From the start of SYNC to the end
// of the last TPDO: 440 + n * 1080 us; n = 6: 6920 us fits, n = 8: 9080 us misses the period.
// Returns -1 when the burst of sends was too slow to be judged.
std::int64_t cycle_span_ns(VirtualBus& master, VirtualBus& devices, int tpdos) {
  const std::int64_t t0 = now_ns();
  for (std::uint32_t id = 1; id <= 3; ++id) EXPECT_TRUE(master.send(numbered(id, 0)));
  EXPECT_TRUE(master.send(CanFrame::data_frame(0x080, {})));
  for (int i = 0; i < tpdos; ++i) {
    EXPECT_TRUE(devices.send(numbered(0x181 + static_cast<std::uint32_t>(i), 0)));
  }
  const bool burst_in_time = now_ns() - t0 < kEightByteNs;
  std::int64_t sync_end = 0;
  std::int64_t last_end = 0;
  for (int i = 0; i < 4; ++i) {  // the devices see the master's frames ...
    const auto f = devices.receive(200ms);
    EXPECT_TRUE(f);
    if (f && f->id == 0x080) sync_end = f->timestamp_ns;
  }
  for (int i = 0; i < tpdos; ++i) {  // ... and the master the devices' TPDOs
    const auto f = master.receive(200ms);
    EXPECT_TRUE(f);
    if (f) last_end = f->timestamp_ns;
  }
  if (!burst_in_time) return -1;
  EXPECT_GT(sync_end, 0);
  return last_end - sync_end + kSyncNs;
}

TEST(VirtualBusBitTime, OverloadedScheduleMissesItsPeriod) {
  constexpr std::int64_t kPeriodNs = 8'000'000;
  for (int attempt = 0; attempt < kAttempts; ++attempt) {
    UniqueBus bus("overload");
    VirtualBusConfig cfg = bus.config();
    cfg.bitrate_bps = kSlowBitrate;
    VirtualBus master(cfg);
    VirtualBus devices(cfg);
    ASSERT_TRUE(master.open());
    ASSERT_TRUE(devices.open());
    const std::int64_t fits = cycle_span_ns(master, devices, 6);
    std::this_thread::sleep_for(20ms);  // let the simulated bus go idle
    const std::int64_t overloaded = cycle_span_ns(master, devices, 8);
    if (fits < 0 || overloaded < 0) continue;
    EXPECT_NEAR(static_cast<double>(fits), 6'920'000.0, 10'000.0);
    EXPECT_LT(fits, kPeriodNs);
    EXPECT_NEAR(static_cast<double>(overloaded), 9'080'000.0, 10'000.0);
    EXPECT_GT(overloaded, kPeriodNs) << "an overloaded schedule must miss its period";
    return;
  }
  GTEST_SKIP() << "every burst of sends was pre-empted for longer than a frame time";
}

TEST(VirtualBusBitTime, AllNodesMustAgreeOnTheBitRate) {
  UniqueBus bus("bitrate");
  VirtualBusConfig cfg = bus.config();
  cfg.bitrate_bps = 500'000;
  VirtualBus a(cfg);
  ASSERT_TRUE(a.open());
  VirtualBus b(bus.config());  // no model
  EXPECT_EQ(b.open().error(), CanErrc::kIncompatible);
}

TEST(VirtualBus, SendAndReceiveDoNotAllocate) {
  UniqueBus bus("alloc");
  VirtualBusConfig cfg = bus.config();
  cfg.bitrate_bps = 1'000'000;
  cfg.jitter_ns = 1000;
  cfg.loss_probability = 0.1;
  VirtualBus a(cfg);
  VirtualBus b(cfg);
  ASSERT_TRUE(a.open());
  ASSERT_TRUE(b.open());
  test::AllocationCounter counter;
  int received = 0;
  for (std::uint32_t i = 0; i < 200; ++i) {
    (void)a.send(numbered(0x181, i));
    while (b.receive(200us)) ++received;
  }
  EXPECT_EQ(counter.count(), 0U);
  EXPECT_GT(received, 100);
}

// Round trip between two processes: how fast a 1 kHz loop can turn frames around. The bound
// is loose (a shared 2-core VM); the figures are printed for docs/can.md.
TEST(VirtualBus, RoundTripBetweenProcessesTakesMicroseconds) {
  UniqueBus bus("latency");
  VirtualBus a(bus.config());
  ASSERT_TRUE(a.open());
  Pipe ready;
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    VirtualBus echo(bus.config());
    if (!echo.open() || !ready.put()) ::_exit(10);
    const auto deadline = std::chrono::steady_clock::now() + 30s;
    while (std::chrono::steady_clock::now() < deadline) {
      auto f = echo.receive(100ms);
      if (!f) continue;
      if (f->id == 0x7FF) ::_exit(0);
      CanFrame back = *f;
      back.id = f->id + 1;
      if (!echo.send(back)) ::_exit(11);
    }
    ::_exit(12);
  }
  ASSERT_TRUE(ready.get());
  constexpr int kRounds = 2000;
  std::vector<std::int64_t> rtt;
  rtt.reserve(kRounds);
  int lost = 0;
  for (int i = 0; i < kRounds; ++i) {
    const std::int64_t t0 = now_ns();
    ASSERT_TRUE(a.send(numbered(0x100, static_cast<std::uint32_t>(i))));
    auto f = a.receive(100ms);
    if (!f || f->id != 0x101 || seq_of(*f) != static_cast<std::uint32_t>(i)) {
      ++lost;
      continue;
    }
    rtt.push_back(now_ns() - t0);
    std::this_thread::sleep_for(200us);  // let the echo go back to sleep: measure wake-ups
  }
  ASSERT_TRUE(a.send(CanFrame::data_frame(0x7FF, {})));
  EXPECT_EQ(wait_child(pid, 10s), 0);
  EXPECT_EQ(lost, 0);
  ASSERT_FALSE(rtt.empty());
  std::sort(rtt.begin(), rtt.end());
  const auto pct = [&](double p) {
    return rtt[static_cast<std::size_t>(p * static_cast<double>(rtt.size() - 1))];
  };
  std::printf("virtual bus round trip over %zu rounds: p50 %.1f us, p99 %.1f us, max %.1f us\n",
              rtt.size(), static_cast<double>(pct(0.5)) / 1e3, static_cast<double>(pct(0.99)) / 1e3,
              static_cast<double>(rtt.back()) / 1e3);
  RecordProperty("rtt_p50_us", static_cast<int>(pct(0.5) / 1000));
  RecordProperty("rtt_p99_us", static_cast<int>(pct(0.99) / 1000));
  EXPECT_LT(pct(0.5), 1'000'000) << "median round trip above 1 ms: wake-ups are not working";
}

}  // namespace
}  // namespace exo::can
