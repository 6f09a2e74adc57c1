#pragma once
/// Real-time settings of a process's real-time thread: SCHED_FIFO priority, mlockall, CPU
/// affinity. Each falls back with one warning where the system does not permit it.
/// Not real-time safe: call once in configure()/activate().

#include <string>
#include <vector>

#include "config/config.hpp"

namespace exo::rt {

struct RtSettings {
  /// SCHED_FIFO priority 1..98 of the real-time thread; 0 keeps SCHED_OTHER.
  int fifo_priority = 0;
  /// CPUs the real-time thread may run on; empty: no pinning.
  std::vector<int> cpu_affinity;
  /// mlockall(MCL_CURRENT | MCL_FUTURE) so page faults cannot stall the loop.
  bool lock_memory = false;
  /// SCHED_FIFO priority 1..98 of the thread that hands queued samples to DDS; 0 keeps
  /// SCHED_OTHER. Below fifo_priority, so the control loop always wins.
  int io_fifo_priority = 0;
  /// Stack to touch at start so its pages are resident [KiB].
  int prefault_stack_kib = 64;

  /// Reads keys `fifo_priority`, `io_fifo_priority`, `cpu_affinity`, `lock_memory`,
  /// `prefault_stack_kib`.
  static RtSettings from_config(const config::Node& node);
};

/// What apply_rt_settings could do; warnings hold one line per setting that fell back.
struct RtApplyReport {
  bool fifo_applied = false;
  bool affinity_applied = false;
  bool memory_locked = false;
  std::vector<std::string> warnings;
};

/// Applies the settings to the calling thread (and mlockall to the process).
RtApplyReport apply_rt_settings(const RtSettings& settings);

/// Runs the calling thread SCHED_OTHER for its lifetime and restores the previous policy and
/// priority afterwards. Threads created meanwhile inherit SCHED_OTHER: a DDS participant for
/// non-real-time traffic (the learner link) made inside it gets ordinary threads, while the
/// real-time participant's threads keep the io priority they inherited.
class ScopedSchedOther {
 public:
  ScopedSchedOther() noexcept;
  ~ScopedSchedOther();
  ScopedSchedOther(const ScopedSchedOther&) = delete;
  ScopedSchedOther& operator=(const ScopedSchedOther&) = delete;

 private:
  int policy_ = 0;
  int priority_ = 0;
  bool changed_ = false;
};

}  // namespace exo::rt
