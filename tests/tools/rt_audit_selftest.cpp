// The audit tool's own check (test_rt_audit): on the audited thread exactly one allocation, one
// free and one lock; another thread allocates and locks meanwhile and must not be counted.
// Expected report: allocations=1 frees=1 locks=1.

#include <atomic>
#include <mutex>
#include <thread>
#include <vector>

#include "rt/rt_audit.hpp"

namespace {
int* volatile g_kept = nullptr;  // volatile: the compiler may not drop the new/delete pair
std::mutex g_mutex;
}  // namespace

int main() {
  std::atomic<bool> go{false};
  std::atomic<bool> done{false};
  std::thread other([&] {
    while (!go.load()) {
    }
    std::vector<int> noise(1000, 1);  // allocates on another thread
    { const std::lock_guard<std::mutex> lock(g_mutex); }
    done.store(true);
  });
  exo::rt::audit_thread_begin("rt_audit_selftest");
  go.store(true);
  g_kept = new int(42);
  { const std::lock_guard<std::mutex> lock(g_mutex); }
  delete g_kept;
  while (!done.load()) {
  }
  exo::rt::audit_thread_end();
  other.join();
  return 0;
}
