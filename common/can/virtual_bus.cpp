#include "can/virtual_bus.hpp"

#include <fcntl.h>
#include <linux/futex.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <climits>
#include <cstring>
#include <limits>

#include "can/bit_timing.hpp"
#include "can/error_frame.hpp"

namespace exo::can {
namespace {

// ---- shared-memory layout (version 1) ----
// Everything shared is a plain integer accessed through std::atomic_ref, so the layout is the
// same for every process and no constructor has to run in shared memory.

constexpr std::uint32_t kMagic = 0x42565845;  // "EXVB"
constexpr std::uint32_t kLayoutVersion = 1;
constexpr std::uint32_t kLocalBits = 24;  // staging index bits in a ring word
constexpr std::uint64_t kLocalMask = (std::uint64_t{1} << kLocalBits) - 1;
constexpr int kMaxPublishAttempts = 1000;

struct alignas(64) Header {
  std::uint32_t magic;
  std::uint32_t version;
  std::uint32_t ready;  // 0 while the creator initialises, then 1
  std::uint32_t ring_capacity;
  std::uint32_t max_nodes;
  std::uint32_t bitrate_bps;
  std::uint64_t total_size;
  // Written by every sender and read by every reader: each on its own cache line.
  alignas(64) std::uint64_t write_index;  // next global sequence number to publish
  alignas(64) std::uint32_t futex_word;   // incremented after every publish
  std::uint32_t waiters;                  // readers inside FUTEX_WAIT
};
static_assert(sizeof(Header) == 192);

struct alignas(64) NodeEntry {
  std::int32_t owner_pid;     // 0 = free
  std::uint32_t generation;   // claims so far
  std::uint64_t local_write;  // next staging sequence number; never reset
  std::uint64_t pad[6];
};
static_assert(sizeof(NodeEntry) == 64);

// Seqlock: seq = 2*l + 1 while local sequence l is being written, 2*l + 2 when complete.
struct StagingSlot {
  std::uint64_t seq;
  std::uint64_t words[4];  // CanFrame (3 words, timestamp = send time) and the global tag
};
static_assert(sizeof(CanFrame) == 3 * sizeof(std::uint64_t));
static_assert(std::atomic_ref<std::uint64_t>::is_always_lock_free);
static_assert(std::atomic_ref<std::uint32_t>::is_always_lock_free);
static_assert(std::atomic_ref<std::int32_t>::is_always_lock_free);

constexpr std::size_t align64(std::size_t n) { return (n + 63) & ~std::size_t{63}; }
std::size_t nodes_offset() { return align64(sizeof(Header)); }
std::size_t ring_offset(std::uint32_t nodes) {
  return nodes_offset() + align64(nodes * sizeof(NodeEntry));
}
std::size_t staging_offset(std::uint32_t cap, std::uint32_t nodes) {
  return ring_offset(nodes) + align64(std::size_t{cap} * sizeof(std::uint64_t));
}
std::size_t segment_size(std::uint32_t cap, std::uint32_t nodes) {
  return staging_offset(cap, nodes) + std::size_t{nodes} * cap * sizeof(StagingSlot);
}

template <typename T>
std::atomic_ref<T> atomic(T& x) noexcept {
  return std::atomic_ref<T>(x);
}

std::int64_t clock_ns(clockid_t clock) noexcept {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
std::int64_t mono_ns() noexcept { return clock_ns(CLOCK_MONOTONIC); }

long futex(std::uint32_t* addr, int op, std::uint32_t value, const timespec* timeout) noexcept {
  // Shared (not FUTEX_PRIVATE_FLAG): the word lives in memory mapped by several processes.
  return syscall(SYS_futex, addr, op, value, timeout, nullptr, 0);
}

bool valid_name(std::string_view name) {
  if (name.empty() || name.size() > 64) return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '-' || c == '.';
  });
}

bool power_of_two(std::uint32_t v) { return v != 0 && (v & (v - 1)) == 0; }

std::string shm_name(std::string_view bus) { return "/exo_vbus_" + std::string(bus); }

bool process_gone(std::int32_t pid) {
  // A zombie still counts as present until it is reaped; see the header comment.
  return pid > 0 && ::kill(pid, 0) != 0 && errno == ESRCH;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

VirtualBusConfig VirtualBusConfig::from_config(const config::Node& n) {
  VirtualBusConfig c;
  c.name = n.get<std::string>("name");
  if (!valid_name(c.name)) n.fail("name", "use 1..64 characters of [A-Za-z0-9_.-]");
  c.ring_capacity =
      n.get_or_in<std::uint32_t>("ring_capacity", c.ring_capacity, 16, 1U << kLocalBits);
  if (!power_of_two(c.ring_capacity)) n.fail("ring_capacity", "must be a power of two");
  c.max_nodes = n.get_or_in<std::uint32_t>("max_nodes", c.max_nodes, 1, 255);
  c.bitrate_bps = n.get_or_in<std::uint32_t>("bitrate_bps", 0, 0, 1'000'000);
  if (c.bitrate_bps != 0 && c.bitrate_bps < 10'000)
    n.fail("bitrate_bps", "0 (off) or 10000..1000000");
  c.rx_queue_capacity =
      n.get_or_in<std::uint32_t>("rx_queue_capacity", c.rx_queue_capacity, 1, 1U << 20);
  c.loss_probability = n.get_or_in("loss_probability", 0.0, 0.0, 1.0);
  c.corruption_probability = n.get_or_in("corruption_probability", 0.0, 0.0, 1.0);
  c.corruption_mode = n.get_enum_or<CorruptionMode>(
      "corruption_mode", CorruptionMode::kDrop,
      {{"drop", CorruptionMode::kDrop}, {"deliver", CorruptionMode::kDeliver}});
  c.delay_ns = static_cast<std::int64_t>(n.get_or_in("delay_us", 0.0, 0.0, 1e6) * 1e3);
  c.jitter_ns = static_cast<std::int64_t>(n.get_or_in("jitter_us", 0.0, 0.0, 1e6) * 1e3);
  c.seed = n.get_or<std::uint64_t>("seed", c.seed);
  c.receive_error_frames = n.get_or("receive_error_frames", false);
  if (n.has("filters")) {
    for (const config::Node& f : n.children("filters", 1, 512)) {
      CanFilter filter;
      filter.extended = f.get_or("extended", false);
      const std::uint32_t limit = filter.extended ? kMaxExtendedId : kMaxStandardId;
      filter.id = f.get_in<std::uint32_t>("id", 0, limit);
      filter.mask = f.get_or_in<std::uint32_t>("mask", limit, 0, limit);
      c.filters.push_back(filter);
    }
  }
  return c;
}

VirtualBus::VirtualBus(VirtualBusConfig config) : config_(std::move(config)) {}

VirtualBus::~VirtualBus() { close(); }

std::string VirtualBus::segment_path(std::string_view bus_name) {
  return "/dev/shm" + shm_name(bus_name);
}

void VirtualBus::unlink(std::string_view bus_name) noexcept {
  if (!valid_name(bus_name)) return;
  (void)::shm_unlink(shm_name(bus_name).c_str());
}

void VirtualBus::fail(CanErrc errc, int err) noexcept {
  status_.has_error = true;
  status_.last_error = errc;
  status_.last_errno = err;
}

CanStatus VirtualBus::open() {
  if (base_ != nullptr) return Ok();
  const VirtualBusConfig& c = config_;
  if (!valid_name(c.name) || !power_of_two(c.ring_capacity) || c.ring_capacity < 16 ||
      c.ring_capacity > (1U << kLocalBits) || c.max_nodes < 1 || c.max_nodes > 255 ||
      c.rx_queue_capacity < 1) {
    fail(CanErrc::kInvalidArgument, EINVAL);
    return Err(CanErrc::kInvalidArgument);
  }
  const std::string name = shm_name(c.name);
  bool creator = true;
  int fd = ::shm_open(name.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0660);
  if (fd < 0 && errno == EEXIST) {
    creator = false;
    fd = ::shm_open(name.c_str(), O_RDWR | O_CLOEXEC, 0);
  }
  if (fd < 0) {
    const int err = errno;
    fail(errc_from_errno(err), err);
    return Err(errc_from_errno(err));
  }
  const auto give_up = [&](CanErrc errc, int err, void* map, std::size_t len) {
    if (map != nullptr && map != MAP_FAILED) ::munmap(map, len);
    ::close(fd);
    if (creator) ::shm_unlink(name.c_str());
    fail(errc, err);
    return Err(errc);
  };

  std::uint32_t cap = c.ring_capacity;
  std::uint32_t nodes = c.max_nodes;
  std::uint32_t bitrate = c.bitrate_bps;
  std::size_t size = segment_size(cap, nodes);
  void* map = nullptr;
  if (creator) {
    if (::ftruncate(fd, static_cast<off_t>(size)) != 0) {
      return give_up(errc_from_errno(errno), errno, nullptr, 0);
    }
    map = ::mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    if (map == MAP_FAILED) return give_up(errc_from_errno(errno), errno, nullptr, 0);
    auto* h = static_cast<Header*>(map);
    h->magic = kMagic;
    h->version = kLayoutVersion;
    h->ring_capacity = cap;
    h->max_nodes = nodes;
    h->bitrate_bps = bitrate;
    h->total_size = size;
    atomic(h->ready).store(1, std::memory_order_release);
  } else {
    // Wait (bounded) for the creator to finish; a segment that never becomes ready is stale.
    const std::int64_t deadline = mono_ns() + 2'000'000'000;
    for (;;) {
      struct stat st {};
      if (::fstat(fd, &st) != 0) return give_up(errc_from_errno(errno), errno, nullptr, 0);
      if (static_cast<std::size_t>(st.st_size) >= sizeof(Header)) {
        void* head = ::mmap(nullptr, sizeof(Header), PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
        if (head == MAP_FAILED) return give_up(errc_from_errno(errno), errno, nullptr, 0);
        auto* h = static_cast<Header*>(head);
        const bool ready = atomic(h->ready).load(std::memory_order_acquire) == 1;
        const Header copy = *h;
        ::munmap(head, sizeof(Header));
        if (ready) {
          if (copy.magic != kMagic || copy.version != kLayoutVersion ||
              !power_of_two(copy.ring_capacity) || copy.ring_capacity > (1U << kLocalBits) ||
              copy.max_nodes < 1 || copy.max_nodes > 255 ||
              copy.total_size != segment_size(copy.ring_capacity, copy.max_nodes) ||
              static_cast<std::size_t>(st.st_size) < copy.total_size) {
            return give_up(CanErrc::kIncompatible, 0, nullptr, 0);
          }
          cap = copy.ring_capacity;
          nodes = copy.max_nodes;
          bitrate = copy.bitrate_bps;
          size = copy.total_size;
          break;
        }
      }
      if (mono_ns() > deadline) return give_up(CanErrc::kIncompatible, 0, nullptr, 0);
      ::usleep(1000);  // open() only, never on the real-time path
    }
    if (bitrate != c.bitrate_bps) return give_up(CanErrc::kIncompatible, 0, nullptr, 0);
    map = ::mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    if (map == MAP_FAILED) return give_up(errc_from_errno(errno), errno, nullptr, 0);
  }

  // Claim a node slot: a free one, else one whose process is gone.
  auto* base = static_cast<unsigned char*>(map);
  auto* table = reinterpret_cast<NodeEntry*>(base + nodes_offset());
  const std::int32_t pid = static_cast<std::int32_t>(::getpid());
  std::uint32_t claimed = nodes;
  for (int pass = 0; pass < 2 && claimed == nodes; ++pass) {
    for (std::uint32_t k = 0; k < nodes && claimed == nodes; ++k) {
      std::int32_t owner = atomic(table[k].owner_pid).load(std::memory_order_acquire);
      const bool take = pass == 0 ? owner == 0 : process_gone(owner);
      if (take && atomic(table[k].owner_pid)
                      .compare_exchange_strong(owner, pid, std::memory_order_acq_rel)) {
        claimed = k;
      }
    }
  }
  if (claimed == nodes) return give_up(CanErrc::kBusFull, 0, map, size);
  atomic(table[claimed].generation).fetch_add(1, std::memory_order_relaxed);

  fd_ = fd;
  base_ = base;
  size_ = size;
  capacity_ = cap;
  max_nodes_ = nodes;
  bitrate_bps_ = bitrate;
  node_ = claimed;
  local_write_ = atomic(table[claimed].local_write).load(std::memory_order_acquire);
  cursor_ = atomic(reinterpret_cast<Header*>(base_)->write_index).load(std::memory_order_acquire);

  arbitration_.assign(bitrate_bps_ > 0 ? c.rx_queue_capacity : 0, Pending{});
  arbitration_count_ = 0;
  queue_.assign(c.rx_queue_capacity, Pending{});
  queue_head_ = 0;
  queue_count_ = 0;
  bus_free_ns_ = 0;
  last_due_ns_ = 0;
  rng_ = c.seed;
  realtime_offset_ns_ = clock_ns(CLOCK_REALTIME) - mono_ns();
  counters_ = {};
  status_ = {};
  status_.state = BusState::kErrorActive;
  return Ok();
}

void VirtualBus::close() noexcept {
  if (base_ == nullptr) return;
  auto* table = reinterpret_cast<NodeEntry*>(base_ + nodes_offset());
  std::int32_t me = static_cast<std::int32_t>(::getpid());
  atomic(table[node_].local_write).store(local_write_, std::memory_order_release);
  // Only free the slot if it is still ours (it is, unless this object crossed a fork()).
  atomic(table[node_].owner_pid).compare_exchange_strong(me, 0, std::memory_order_acq_rel);
  ::munmap(base_, size_);
  ::close(fd_);
  base_ = nullptr;
  fd_ = -1;
  status_.state = BusState::kClosed;
}

// ---------------------------------------------------------------------------------------------
// Real-time path.
// ---------------------------------------------------------------------------------------------

CanStatus VirtualBus::send(const CanFrame& in) noexcept {
  if (base_ == nullptr) {
    ++counters_.tx_dropped;
    fail(CanErrc::kNotOpen, 0);
    return Err(CanErrc::kNotOpen);
  }
  if (!in.is_valid() || in.is_error()) {
    ++counters_.tx_dropped;
    fail(CanErrc::kInvalidArgument, 0);
    return Err(CanErrc::kInvalidArgument);
  }
  CanFrame f = in;
  for (std::size_t i = f.is_remote() ? 0 : f.dlc; i < f.data.size(); ++i) f.data[i] = 0;
  f.reserved = 0;

  auto* h = reinterpret_cast<Header*>(base_);
  auto* table = reinterpret_cast<NodeEntry*>(base_ + nodes_offset());
  auto* ring = reinterpret_cast<std::uint64_t*>(base_ + ring_offset(max_nodes_));
  auto* staging = reinterpret_cast<StagingSlot*>(base_ + staging_offset(capacity_, max_nodes_));
  const std::uint64_t mask = capacity_ - 1;

  // Reserve the staging slot first, so a successor that reclaims this node after a crash never
  // reuses a slot that a published ring word may point to.
  const std::uint64_t l = local_write_++;
  atomic(table[node_].local_write).store(local_write_, std::memory_order_release);
  StagingSlot& st = staging[std::size_t{node_} * capacity_ + (l & mask)];

  std::uint64_t i = atomic(h->write_index).load(std::memory_order_acquire);
  bool published = false;
  for (int attempt = 0; attempt < kMaxPublishAttempts && !published; ++attempt) {
    std::uint64_t& slot = ring[i & mask];
    std::uint64_t seen = atomic(slot).load(std::memory_order_acquire);
    const auto want = static_cast<std::uint32_t>(i + 1);
    const auto have = static_cast<std::uint32_t>(seen >> 32);
    if (have == want) {
      // Published by someone who has not advanced the index yet (or died before): help.
      std::uint64_t expected = i;
      if (atomic(h->write_index)
              .compare_exchange_strong(expected, i + 1, std::memory_order_acq_rel)) {
        i = i + 1;
      } else {
        i = expected;
      }
      continue;
    }
    if (static_cast<std::int32_t>(have - want) > 0) {  // our index is stale
      i = atomic(h->write_index).load(std::memory_order_acquire);
      continue;
    }
    // Stage the frame for global index i: send time now, tag of i.
    f.timestamp_ns = mono_ns();
    std::uint64_t words[3];
    std::memcpy(words, &f, sizeof words);
    atomic(st.seq).store(2 * l + 1, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_release);
    for (int w = 0; w < 3; ++w) atomic(st.words[w]).store(words[w], std::memory_order_relaxed);
    atomic(st.words[3]).store(want, std::memory_order_relaxed);
    atomic(st.seq).store(2 * l + 2, std::memory_order_release);

    const std::uint64_t word =
        (std::uint64_t{want} << 32) | (std::uint64_t{node_} << kLocalBits) | (l & kLocalMask);
    if (atomic(slot).compare_exchange_strong(seen, word, std::memory_order_acq_rel,
                                             std::memory_order_acquire)) {
      std::uint64_t expected = i;
      atomic(h->write_index).compare_exchange_strong(expected, i + 1, std::memory_order_acq_rel);
      published = true;
    }
    // else: another node took slot i; the next round helps it along and tries i + 1.
  }
  if (!published) {
    ++counters_.tx_dropped;
    fail(CanErrc::kWouldBlock, EAGAIN);
    return Err(CanErrc::kWouldBlock);
  }
  // The word changes with every frame even while wake-ups are held, so a reader about to
  // wait sees the frame (FUTEX_WAIT returns EAGAIN); only the wake of sleeping readers waits.
  atomic(h->futex_word).fetch_add(1, std::memory_order_seq_cst);
  if (wake_hold_depth_ > 0) {
    wake_pending_ = true;
  } else {
    wake_readers();
  }
  ++counters_.tx_frames;
  return Ok();
}

void VirtualBus::wake_readers() noexcept {
  auto* h = reinterpret_cast<Header*>(base_);
  if (atomic(h->waiters).load(std::memory_order_seq_cst) != 0) {
    (void)futex(&h->futex_word, FUTEX_WAKE, INT_MAX, nullptr);
  }
}

void VirtualBus::release_wakeups() noexcept {
  if (wake_hold_depth_ > 0) --wake_hold_depth_;
  if (wake_hold_depth_ == 0 && wake_pending_) {
    wake_pending_ = false;
    if (base_ != nullptr) wake_readers();
  }
}

bool VirtualBus::passes_filters(const CanFrame& frame) const noexcept {
  if (config_.filters.empty()) return true;
  for (const CanFilter& f : config_.filters) {
    if (f.matches(frame)) return true;
  }
  return false;
}

std::uint64_t VirtualBus::next_random() noexcept {
  // splitmix64: tiny, seedable, good enough for fault injection.
  std::uint64_t z = (rng_ += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

double VirtualBus::uniform01() noexcept {
  return static_cast<double>(next_random() >> 11) * 0x1.0p-53;
}

void VirtualBus::ingest() noexcept {
  auto* h = reinterpret_cast<Header*>(base_);
  auto* ring = reinterpret_cast<std::uint64_t*>(base_ + ring_offset(max_nodes_));
  auto* staging = reinterpret_cast<StagingSlot*>(base_ + staging_offset(capacity_, max_nodes_));
  const std::uint64_t mask = capacity_ - 1;
  const bool model = bitrate_bps_ > 0;
  for (;;) {
    if (model ? arbitration_count_ >= arbitration_.size() : queue_count_ >= queue_.size()) return;
    const std::uint64_t r = cursor_;
    const std::uint64_t word = atomic(ring[r & mask]).load(std::memory_order_acquire);
    const auto want = static_cast<std::uint32_t>(r + 1);
    const auto have = static_cast<std::uint32_t>(word >> 32);
    if (have != want) {
      if (static_cast<std::int32_t>(have - want) < 0) return;  // not published yet
      // Lapped: the writers overwrote what we had not read. Skip to half a ring behind them.
      const std::uint64_t head = atomic(h->write_index).load(std::memory_order_acquire);
      std::uint64_t next = head > capacity_ / 2 ? head - capacity_ / 2 : 0;
      if (next <= r) next = r + 1;
      ++counters_.rx_overruns;
      counters_.rx_lost += next - r;
      cursor_ = next;
      continue;
    }
    cursor_ = r + 1;
    const auto sender = static_cast<std::uint32_t>((word >> kLocalBits) & 0xFFU);
    const std::uint64_t local = word & kLocalMask;
    if (sender >= max_nodes_) {
      ++counters_.rx_lost;
      continue;
    }
    StagingSlot& st = staging[std::size_t{sender} * capacity_ + (local & mask)];
    const std::uint64_t s1 = atomic(st.seq).load(std::memory_order_acquire);
    std::uint64_t words[4];
    for (int w = 0; w < 4; ++w) words[w] = atomic(st.words[w]).load(std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_acquire);
    const std::uint64_t s2 = atomic(st.seq).load(std::memory_order_relaxed);
    const bool intact = s1 == s2 && s1 >= 2 && (s1 & 1U) == 0 &&
                        ((s1 / 2 - 1) & kLocalMask) == local &&
                        static_cast<std::uint32_t>(words[3]) == want;
    if (!intact) {
      // The sender has since reused its staging slot: this reader was too slow for it.
      ++counters_.rx_overruns;
      ++counters_.rx_lost;
      continue;
    }
    CanFrame f;
    std::memcpy(&f, words, sizeof f);
    accept(f, sender, r);
  }
}

void VirtualBus::accept(const CanFrame& frame, std::uint32_t sender, std::uint64_t seq) noexcept {
  const bool deliver = sender != node_ && passes_filters(frame);
  if (bitrate_bps_ > 0) {
    // Our own frames and filtered ones occupy the simulated bus too.
    Pending& p = arbitration_[arbitration_count_++];
    p.frame = frame;
    p.ready_ns = frame.timestamp_ns;
    p.seq = seq;
    p.key = arbitration_key(frame);
    p.bits = worst_case_frame_bits(frame);
    p.deliver = deliver;
    return;
  }
  if (deliver) enqueue(frame, frame.timestamp_ns);
}

void VirtualBus::enqueue(CanFrame frame, std::int64_t at_ns) noexcept {
  if (config_.loss_probability > 0.0 && uniform01() < config_.loss_probability) {
    ++counters_.injected_loss;
    return;
  }
  if (config_.corruption_probability > 0.0 && uniform01() < config_.corruption_probability) {
    ++counters_.injected_corruption;
    const std::size_t data_bits = frame.is_remote() ? 0 : std::size_t{frame.dlc} * 8;
    if (config_.corruption_mode == CorruptionMode::kDeliver && data_bits > 0) {
      const std::size_t bit = static_cast<std::size_t>(next_random() % data_bits);
      frame.data[bit / 8] = static_cast<std::uint8_t>(frame.data[bit / 8] ^ (1U << (bit % 8)));
    } else {
      // What a controller does with a CRC error: drop it, count it, maybe report it.
      ++counters_.error_frames;
      ++counters_.protocol_errors;
      if (!config_.receive_error_frames) return;
      CanErrorInfo info;
      info.protocol = true;
      info.protocol_location = 0x08;  // CAN_ERR_PROT_LOC_CRC_SEQ
      frame = encode_error_frame(info);
    }
  }
  std::int64_t due = at_ns + config_.delay_ns;
  if (config_.jitter_ns > 0) {
    due += static_cast<std::int64_t>(next_random() %
                                     static_cast<std::uint64_t>(config_.jitter_ns + 1));
  }
  due = std::max(due, last_due_ns_);
  last_due_ns_ = due;
  Pending& p = queue_[(queue_head_ + queue_count_) % queue_.size()];
  p.frame = frame;
  p.ready_ns = due;
  ++queue_count_;
}

void VirtualBus::advance_model(std::int64_t now_ns) noexcept {
  while (arbitration_count_ > 0 && queue_count_ < queue_.size()) {
    std::int64_t earliest = std::numeric_limits<std::int64_t>::max();
    for (std::size_t k = 0; k < arbitration_count_; ++k) {
      earliest = std::min(earliest, arbitration_[k].ready_ns);
    }
    const std::int64_t start = std::max(bus_free_ns_, earliest);
    if (start > now_ns) return;  // the bus is still busy (or idle until the next frame)
    std::size_t best = arbitration_count_;
    for (std::size_t k = 0; k < arbitration_count_; ++k) {
      const Pending& p = arbitration_[k];
      if (p.ready_ns > start) continue;
      if (best == arbitration_count_ || p.key < arbitration_[best].key ||
          (p.key == arbitration_[best].key && p.seq < arbitration_[best].seq)) {
        best = k;
      }
    }
    const Pending winner = arbitration_[best];
    arbitration_[best] = arbitration_[--arbitration_count_];
    const std::int64_t end = start + bits_to_ns(winner.bits, bitrate_bps_);
    bus_free_ns_ = end;
    if (winner.deliver) enqueue(winner.frame, end);
  }
}

Result<CanFrame, CanErrc> VirtualBus::receive(std::chrono::nanoseconds timeout) noexcept {
  if (base_ == nullptr) {
    fail(CanErrc::kNotOpen, 0);
    return Err(CanErrc::kNotOpen);
  }
  auto* h = reinterpret_cast<Header*>(base_);
  const std::int64_t deadline = mono_ns() + std::max<std::int64_t>(timeout.count(), 0);
  for (;;) {
    // Read the futex word before looking at the ring, so a publish after the look wakes us.
    const std::uint32_t seen = atomic(h->futex_word).load(std::memory_order_seq_cst);
    ingest();
    const std::int64_t now = mono_ns();
    std::int64_t wake = deadline;
    if (bitrate_bps_ > 0) {
      advance_model(now);
      if (arbitration_count_ > 0 && queue_count_ < queue_.size()) {
        std::int64_t earliest = std::numeric_limits<std::int64_t>::max();
        for (std::size_t k = 0; k < arbitration_count_; ++k) {
          earliest = std::min(earliest, arbitration_[k].ready_ns);
        }
        wake = std::min(wake, std::max(bus_free_ns_, earliest));
      }
    }
    if (queue_count_ > 0) {
      Pending& p = queue_[queue_head_];
      if (p.ready_ns <= now) {
        CanFrame f = p.frame;
        // Monotonic event time to the CLOCK_REALTIME stamp SocketCAN would give. The offset is
        // read between two monotonic reads and only taken when that bracket is tight (a
        // preemption between the reads made it wrong by microseconds: stamps 3 us out of
        // order, VirtualBus.JitterNeverReordersFrames failed 5 of 30 runs), and only when the
        // clocks really moved apart (an NTP step or slew beyond 20 us).
        const std::int64_t before = mono_ns();
        const std::int64_t real = clock_ns(CLOCK_REALTIME);
        const std::int64_t after = mono_ns();
        const std::int64_t offset = real - before / 2 - after / 2;
        if (after - before < 2000 &&
            (offset - realtime_offset_ns_ > 20'000 || realtime_offset_ns_ - offset > 20'000)) {
          realtime_offset_ns_ = offset;
        }
        f.timestamp_ns = p.ready_ns + realtime_offset_ns_;
        queue_head_ = (queue_head_ + 1) % queue_.size();
        --queue_count_;
        ++counters_.rx_frames;
        return f;
      }
      wake = std::min(wake, p.ready_ns);
    }
    if (now >= deadline) return Err(CanErrc::kTimeout);
    const std::int64_t wait_ns = std::max<std::int64_t>(wake - now, 1000);
    timespec rel{};
    rel.tv_sec = static_cast<time_t>(wait_ns / 1'000'000'000);
    rel.tv_nsec = static_cast<long>(wait_ns % 1'000'000'000);
    atomic(h->waiters).fetch_add(1, std::memory_order_seq_cst);
    (void)futex(&h->futex_word, FUTEX_WAIT, seen, &rel);  // EAGAIN, ETIMEDOUT, EINTR: re-check
    atomic(h->waiters).fetch_sub(1, std::memory_order_seq_cst);
  }
}

}  // namespace exo::can
