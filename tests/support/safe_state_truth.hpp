#pragma once
/// When did the drives get the safe state after the controller's last JointCommand? Read from
/// exo_sim's ground truth, counted in SYNC cycles from the SYNC that command was computed for.
///
/// The sim's SYNC count (`syncs`) is the master's seq only if the drives heard every SYNC;
/// with `can_io.master.sync_counter: true` each row also carries the SYNC's CiA 301 counter
/// byte (1 + (seq - 1) % 240), and every row is checked against it.

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "ground_truth_csv.hpp"

namespace exo::test {

struct SafeStateAtDrives {
  long long after_syncs = -1;   ///< zero torque from SYNC last_seq + after_syncs on; -1: never
  long long safe_mono_ns = -1;  ///< first row of the lasting safe state
  /// SYNCs after last_seq of that first row (>= after_syncs: rows may skip SYNCs).
  long long first_zero_row_after = -1;
  bool exact = false;          ///< after_syncs from the `last_torque_sync` column, not the rows
  double max_abs_nm = 0;       ///< largest torque command the drives ever received
  bool saw_torque = false;     ///< non-zero torque up to the SYNC of the last command
  std::size_t rows = 0;        ///< rows with a SYNC count
  std::size_t misaligned = 0;  ///< rows whose counter byte does not match their SYNC count
};

/// The safe state looked for is zero torque (the default `safe_state: zero_torque`): all four
/// commands exactly 0.
inline SafeStateAtDrives safe_state_after_last_command(const std::string& truth_path,
                                                       unsigned long long last_seq) {
  static const char* kNames[] = {"tau_command_right_hip_nm", "tau_command_right_knee_nm",
                                 "tau_command_left_hip_nm", "tau_command_left_knee_nm"};
  const GroundTruthCsv csv(truth_path);
  const std::vector<double>& mono = csv.column("mono_ns");
  const std::vector<double>& syncs = csv.column("syncs");
  const std::vector<double>& counter = csv.column("sync_counter");
  std::array<const std::vector<double>*, 4> command{};
  for (std::size_t j = 0; j < 4; ++j) command[j] = &csv.column(kNames[j]);
  SafeStateAtDrives r;
  if (mono.empty() || syncs.empty() || counter.empty() || command[3]->empty()) return r;
  long long safe_sync = -1;
  for (std::size_t i = 0; i < csv.rows(); ++i) {
    const auto sync = static_cast<long long>(syncs[i]);
    if (sync > 0) {
      ++r.rows;
      if (static_cast<long long>(counter[i]) != 1 + (sync - 1) % 240) ++r.misaligned;
    }
    bool zero = true;
    for (std::size_t j = 0; j < 4; ++j) {
      const double v = (*command[j])[i];
      r.max_abs_nm = std::max(r.max_abs_nm, std::abs(v));
      if (v != 0.0) zero = false;
    }
    if (sync <= static_cast<long long>(last_seq)) {
      if (!zero) r.saw_torque = true;
      continue;
    }
    if (zero && r.safe_mono_ns < 0) {
      r.safe_mono_ns = static_cast<long long>(mono[i]);
      safe_sync = sync;
    }
    if (!zero) r.safe_mono_ns = -1;  // torque again later: not a lasting safe state
  }
  if (r.safe_mono_ns >= 0) {
    r.first_zero_row_after = safe_sync - static_cast<long long>(last_seq);
    r.after_syncs = r.first_zero_row_after;
    // The exact SYNC: the one after the newest that carried torque. A row is only written when
    // exo_sim's thread runs; after a stall of a few ms its rows skip SYNCs, and the first zero
    // row may be a SYNC later than the drives' zero.
    const std::vector<double>& last_torque = csv.column("last_torque_sync");
    if (!last_torque.empty()) {
      r.exact = true;
      r.after_syncs = std::max(static_cast<long long>(last_torque.back()) + 1,
                               static_cast<long long>(last_seq) + 1) -
                      static_cast<long long>(last_seq);
    }
  }
  return r;
}

}  // namespace exo::test
