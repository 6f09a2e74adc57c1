#pragma once
/// The one rule for a sample's seq going back. exo_can_io numbers the cycles and every sample
/// downstream carries that seq: a seq that repeats or goes back by at most kSeqRestartGap is
/// stale (refused), one further back is a restarted exo_can_io counting from 0 again (taken
/// as a fresh start). exo_gait_phase, exo_trajectory and exo_impedance all judge by it.

#include <cstdint>

namespace exo {

inline constexpr std::uint64_t kSeqRestartGap = 16;

/// True when `seq` is so far behind `newest` that the count restarted. Real-time safe.
constexpr bool is_seq_restart(std::uint64_t seq, std::uint64_t newest) noexcept {
  return seq + kSeqRestartGap < newest;
}

}  // namespace exo
