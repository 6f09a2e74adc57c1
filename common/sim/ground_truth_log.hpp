#pragma once
/// CSV writer of the simulator's ground truth, one row per call.
///
/// Columns (header row written by open(); joints in the order right_hip, right_knee, left_hip,
/// left_knee; legs right, left):
///   time_s,
///   exo_q_<joint>_rad x4, pilot_q_<joint>_rad x4, exo_qd_<joint>_rad_s x4,
///   tau_applied_<joint>_nm x4, cuff_force_<joint>_n x4,
///   gait_phase_<leg>_rad x2, heel_contact_<leg> x2 (0/1),
///   toe_contact_<leg> x2 (0/1), pilot_qi_<joint>_rad x4 (intended), tau_command_<joint>_nm x4,
///   mono_ns (CLOCK_MONOTONIC of the row, 0 in-process), syncs (SYNCs the drives received),
///   sync_counter (the last SYNC's CiA 301 counter byte), last_torque_sync (syncs at the newest
///   SYNC with a non-zero torque command; all three 0 in-process)
/// Numbers are printed with %.9g; contacts as 0 or 1. docs/sim_model.md has the same list.
///
/// Not meant for the real-time thread (it does file I/O), but write() allocates nothing: it
/// formats into a fixed buffer and hands it to a FILE* with a large user buffer set at open().
/// The service copies GroundTruth (a plain struct) through a queue to a writer thread.

#include <cstdio>
#include <memory>
#include <string>

#include "sim/simulator.hpp"

namespace exo::sim {

class GroundTruthLog {
 public:
  /// Opens (truncates) the file and writes the header row. Throws std::runtime_error naming the
  /// path and the system's reason if it cannot. Not real-time safe.
  static GroundTruthLog open(const std::string& path);

  /// The header row without the newline.
  static std::string header();

  /// Appends one row. Returns false if the write failed (disk full, ...). Allocates nothing.
  [[nodiscard]] bool write(const GroundTruth& truth) noexcept;
  /// Flushes the user buffer to the file. Returns false on error.
  [[nodiscard]] bool flush() noexcept;
  /// Rows written since open().
  std::uint64_t rows() const noexcept { return rows_; }

 private:
  struct Closer {
    void operator()(std::FILE* f) const noexcept { std::fclose(f); }
  };
  GroundTruthLog() = default;

  std::unique_ptr<char[]> buffer_;  // the FILE*'s buffer; declared first so it outlives file_
  std::unique_ptr<std::FILE, Closer> file_;
  std::uint64_t rows_ = 0;
};

}  // namespace exo::sim
