#pragma once
/// Hooks for the real-time audit tool (tests/tools/rt_audit_preload.cpp, LD_PRELOAD): the
/// runner marks the stretch of its real-time thread that must not allocate or lock. Without the
/// tool loaded both calls do nothing. The thread is also named "exo-rt" (visible in top -H,
/// ps -L), so a person can find it.
///
/// Neither call is real-time safe (dlsym, once); they bracket the loop, outside it.

namespace exo::rt {

/// From now on, every allocation, free and mutex lock of the calling thread is counted by the
/// tool. `service`: the name in its report.
void audit_thread_begin(const char* service) noexcept;
/// Ends the audited stretch and makes the tool write its report (stderr and the file named by
/// EXO_RT_AUDIT_FILE).
void audit_thread_end() noexcept;

}  // namespace exo::rt
