#include "faulty_bus.hpp"

#include <algorithm>
#include <chrono>

#include "rt/clock.hpp"

namespace exo::sim_service {

const char* to_string(LossDirection d) noexcept {
  switch (d) {
    case LossDirection::kBoth:
      return "both";
    case LossDirection::kSend:
      return "send";
    case LossDirection::kReceive:
      return "receive";
  }
  return "?";
}

const char* to_string(Corruption c) noexcept {
  switch (c) {
    case Corruption::kDlc:
      return "dlc";
    case Corruption::kPayload:
      return "payload";
  }
  return "?";
}

FaultyBus::FaultyBus(std::unique_ptr<can::CanBus> inner, std::uint64_t seed)
    : inner_(std::move(inner)), rng_(seed) {}

void FaultyBus::set_loss(double rate, LossDirection direction, std::int64_t until_ns) noexcept {
  // NaN becomes 0 (no loss): !(rate > 0).
  rate_ = rate > 0.0 ? std::min(rate, 1.0) : 0.0;
  direction_ = direction;
  until_ns_ = until_ns;
}

void FaultyBus::corrupt_next(std::uint32_t count, Corruption how) noexcept {
  const std::uint64_t sum = std::uint64_t{corrupt_left_} + count;
  corrupt_left_ = static_cast<std::uint32_t>(std::min<std::uint64_t>(sum, UINT32_MAX));
  how_ = how;
}

bool FaultyBus::drop(LossDirection direction) noexcept {
  if (rate_ <= 0.0) return false;
  if (direction_ != LossDirection::kBoth && direction_ != direction) return false;
  if (until_ns_ != 0 && rt::now_ns() >= until_ns_) {
    rate_ = 0.0;  // the loss is over; no more clock reads
    return false;
  }
  return rng_.uniform() < rate_;
}

void FaultyBus::damage(can::CanFrame& frame) noexcept {
  const std::uint64_t bits = rng_.next();
  if (how_ == Corruption::kPayload && frame.dlc > 0 && !frame.is_remote()) {
    for (std::size_t i = 0; i < frame.dlc; ++i) {
      frame.data[i] = static_cast<std::uint8_t>(bits >> (8 * i));
    }
    return;
  }
  // A wrong length (also for a frame without data bytes to garble): 8 bytes become 7 (the
  // dropped byte is zeroed, as CanFrame keeps bytes past dlc), shorter frames get one byte more.
  if (frame.dlc >= can::kMaxClassicDlc) {
    frame.dlc = can::kMaxClassicDlc - 1;
    frame.data[frame.dlc] = 0;
  } else {
    frame.data[frame.dlc] = static_cast<std::uint8_t>(bits);
    ++frame.dlc;
  }
}

can::CanStatus FaultyBus::send(const can::CanFrame& frame) noexcept {
  if (drop(LossDirection::kSend)) {
    ++fault_counters_.dropped_sent;
    return can::Ok();
  }
  if (corrupt_left_ == 0) return inner_->send(frame);
  can::CanFrame damaged = frame;
  damage(damaged);
  const can::CanStatus st = inner_->send(damaged);
  if (st) {
    --corrupt_left_;
    ++fault_counters_.corrupted;
  }
  return st;
}

can::Result<can::CanFrame, can::CanErrc> FaultyBus::receive(
    std::chrono::nanoseconds timeout) noexcept {
  if (rate_ <= 0.0 || direction_ == LossDirection::kSend) return inner_->receive(timeout);
  // A dropped frame must not cut the wait short: wait on for the rest of the timeout.
  const std::int64_t deadline_ns = rt::now_ns() + timeout.count();
  for (;;) {
    auto r = inner_->receive(timeout);
    if (!r || r.value().is_error() || !drop(LossDirection::kReceive)) return r;
    ++fault_counters_.dropped_received;
    timeout = std::chrono::nanoseconds(std::max<std::int64_t>(deadline_ns - rt::now_ns(), 0));
  }
}

can::BusCounters FaultyBus::counters() const noexcept {
  can::BusCounters c = inner_->counters();
  c.injected_loss += fault_counters_.dropped_sent + fault_counters_.dropped_received;
  c.injected_corruption += fault_counters_.corrupted;
  return c;
}

}  // namespace exo::sim_service
