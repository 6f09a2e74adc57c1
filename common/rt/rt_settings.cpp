#include "rt/rt_settings.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstring>

namespace exo::rt {

RtSettings RtSettings::from_config(const config::Node& node) {
  RtSettings s;
  s.fifo_priority = node.get_or_in("fifo_priority", s.fifo_priority, 0, 98);
  s.io_fifo_priority = node.get_or_in("io_fifo_priority", s.io_fifo_priority, 0, 98);
  if (s.fifo_priority > 0 && s.io_fifo_priority >= s.fifo_priority) {
    node.fail("io_fifo_priority",
              "must be below fifo_priority (" + std::to_string(s.fifo_priority) + ")");
  }
  if (node.has("cpu_affinity")) {
    const long cpus = sysconf(_SC_NPROCESSORS_CONF);
    s.cpu_affinity = node.get_list<int>("cpu_affinity", 0, 1024);
    for (std::size_t i = 0; i < s.cpu_affinity.size(); ++i) {
      if (s.cpu_affinity[i] < 0 || s.cpu_affinity[i] >= cpus) {
        node.fail("cpu_affinity[" + std::to_string(i) + "]",
                  "CPU " + std::to_string(s.cpu_affinity[i]) +
                      " does not exist (this machine has " + std::to_string(cpus) + ")");
      }
    }
  }
  s.lock_memory = node.get_or("lock_memory", s.lock_memory);
  s.prefault_stack_kib = node.get_or_in("prefault_stack_kib", s.prefault_stack_kib, 0, 8192);
  return s;
}

namespace {
void prefault_stack(int kib) {
  if (kib <= 0) return;
  // Touch the pages now so the loop never takes a page fault on its stack.
  constexpr std::size_t kMax = 8192 * 1024;
  const std::size_t n = std::min<std::size_t>(static_cast<std::size_t>(kib) * 1024, kMax);
  volatile unsigned char* buf = static_cast<unsigned char*>(__builtin_alloca(n));
  for (std::size_t i = 0; i < n; i += 4096) buf[i] = 0;
}
}  // namespace

RtApplyReport apply_rt_settings(const RtSettings& settings) {
  RtApplyReport report;
  if (settings.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      report.memory_locked = true;
    } else {
      report.warnings.push_back(std::string("mlockall refused, memory not locked: ") +
                                std::strerror(errno));
    }
  }
  if (!settings.cpu_affinity.empty()) {
    cpu_set_t set;
    CPU_ZERO(&set);
    for (int cpu : settings.cpu_affinity) CPU_SET(static_cast<std::size_t>(cpu), &set);
    const int rc = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
    if (rc == 0) {
      report.affinity_applied = true;
    } else {
      report.warnings.push_back(std::string("CPU affinity refused, thread not pinned: ") +
                                std::strerror(rc));
    }
  }
  if (settings.fifo_priority > 0) {
    sched_param param{};
    param.sched_priority = settings.fifo_priority;
    const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
    if (rc == 0) {
      report.fifo_applied = true;
    } else {
      report.warnings.push_back(std::string("SCHED_FIFO refused, running SCHED_OTHER: ") +
                                std::strerror(rc));
    }
  }
  prefault_stack(settings.prefault_stack_kib);
  return report;
}

ScopedSchedOther::ScopedSchedOther() noexcept {
  sched_param p{};
  if (pthread_getschedparam(pthread_self(), &policy_, &p) != 0) return;
  priority_ = p.sched_priority;
  if (policy_ == SCHED_OTHER) return;
  sched_param other{};
  changed_ = pthread_setschedparam(pthread_self(), SCHED_OTHER, &other) == 0;
}

ScopedSchedOther::~ScopedSchedOther() {
  if (!changed_) return;
  sched_param p{};
  p.sched_priority = priority_;
  (void)pthread_setschedparam(pthread_self(), policy_, &p);
}

}  // namespace exo::rt
