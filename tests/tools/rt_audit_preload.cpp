// The real-time audit (issue 10): an LD_PRELOAD library that counts, on the real-time thread
// of a service only, every heap allocation, free and blocking lock after start-up.
//
//   LD_PRELOAD=build/lib/librt_audit.so EXO_RT_AUDIT_FILE=/tmp/audit.txt exo_impedance ...
//
// The service's runner calls exo_rt_audit_begin() when its loop starts and exo_rt_audit_end()
// when it stops (common/rt/rt_audit.hpp; found with dlsym, so the services do not link this).
// Between the two, on that thread:
//   allocations  malloc, calloc, realloc, memalign, aligned_alloc, posix_memalign, valloc,
//                pvalloc (operator new and every container go through malloc);
//   frees        free of a non-null pointer (glibc's free can take an arena lock);
//   locks        pthread_mutex_lock, pthread_mutex_timedlock, pthread_rwlock_rdlock,
//                pthread_rwlock_wrlock (std::mutex, std::shared_mutex and Fast DDS's history
//                mutexes go through these; try-locks never block and are not counted).
// At the end one line goes to stderr and is appended to EXO_RT_AUDIT_FILE:
//   rt_audit service=exo_impedance pid=123 audited_s=10.02 allocations=0 bytes=0 frees=0
//   locks=0 sites=-
// `sites`: where the first offences came from (caller address resolved by dladdr).
// Calls inside glibc itself do not go through the interposed symbols and are not seen; a
// process killed by a signal writes no report.
//
// The library itself allocates nothing and locks nothing on the counted path: the counters are
// atomics, the per-thread flag is initial-exec TLS (no __tls_get_addr, which may allocate).

#include <dlfcn.h>
#include <fcntl.h>
#include <pthread.h>
#include <stdlib.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <cinttypes>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void* __libc_valloc(std::size_t size);
void* __libc_pvalloc(std::size_t size);
void __libc_free(void* p);
}

namespace {

enum Kind : int { kAlloc = 0, kFree, kLock };
const char* const kKindNames[] = {"alloc", "free", "lock"};

__attribute__((tls_model("initial-exec"))) thread_local bool t_audited = false;

std::atomic<std::uint64_t> g_allocations{0};
std::atomic<std::uint64_t> g_bytes{0};
std::atomic<std::uint64_t> g_frees{0};
std::atomic<std::uint64_t> g_locks{0};
constexpr int kSites = 6;
std::atomic<void*> g_site[kSites];
std::atomic<int> g_site_kind[kSites];
std::atomic<int> g_sites_used{0};
char g_service[64] = "?";
std::int64_t g_begin_ns = 0;

std::int64_t now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

inline void note(Kind kind, void* caller, std::size_t bytes) {
  if (!t_audited) return;
  switch (kind) {
    case kAlloc:
      g_allocations.fetch_add(1, std::memory_order_relaxed);
      g_bytes.fetch_add(bytes, std::memory_order_relaxed);
      break;
    case kFree:
      g_frees.fetch_add(1, std::memory_order_relaxed);
      break;
    case kLock:
      g_locks.fetch_add(1, std::memory_order_relaxed);
      break;
  }
  int slot = g_sites_used.load(std::memory_order_relaxed);
  while (slot < kSites && !g_sites_used.compare_exchange_weak(slot, slot + 1)) {
  }
  if (slot < kSites) {
    g_site[slot].store(caller, std::memory_order_relaxed);
    g_site_kind[slot].store(kind, std::memory_order_relaxed);
  }
}

using MutexFn = int (*)(pthread_mutex_t*);
using MutexTimedFn = int (*)(pthread_mutex_t*, const timespec*);
using RwFn = int (*)(pthread_rwlock_t*);
MutexFn real_mutex_lock = nullptr;
MutexTimedFn real_mutex_timedlock = nullptr;
RwFn real_rdlock = nullptr;
RwFn real_wrlock = nullptr;

// The real lock functions: before main, or at the first lock if another library's constructor
// locks before this one has run.
__attribute__((constructor)) void resolve() {
  real_mutex_lock = reinterpret_cast<MutexFn>(dlsym(RTLD_NEXT, "pthread_mutex_lock"));
  real_mutex_timedlock =
      reinterpret_cast<MutexTimedFn>(dlsym(RTLD_NEXT, "pthread_mutex_timedlock"));
  real_rdlock = reinterpret_cast<RwFn>(dlsym(RTLD_NEXT, "pthread_rwlock_rdlock"));
  real_wrlock = reinterpret_cast<RwFn>(dlsym(RTLD_NEXT, "pthread_rwlock_wrlock"));
}

void append_site(char* out, std::size_t cap, void* addr, int kind) {
  Dl_info info{};
  char one[256];
  if (dladdr(addr, &info) != 0 && info.dli_fname != nullptr) {
    const char* file = std::strrchr(info.dli_fname, '/');
    file = file != nullptr ? file + 1 : info.dli_fname;
    const auto base = reinterpret_cast<std::uintptr_t>(info.dli_saddr != nullptr ? info.dli_saddr
                                                                                 : info.dli_fbase);
    std::snprintf(one, sizeof one, "%s:%s(%s+0x%" PRIxPTR ")", kKindNames[kind], file,
                  info.dli_sname != nullptr ? info.dli_sname : "?",
                  reinterpret_cast<std::uintptr_t>(addr) - base);
  } else {
    std::snprintf(one, sizeof one, "%s:%p", kKindNames[kind], addr);
  }
  const std::size_t used = std::strlen(out);
  std::snprintf(out + used, cap - used, "%s%s", used == 0 ? "" : ",", one);
}

}  // namespace

extern "C" {

__attribute__((visibility("default"))) void exo_rt_audit_begin(const char* service) {
  std::snprintf(g_service, sizeof g_service, "%s", service != nullptr ? service : "?");
  g_begin_ns = now_ns();
  t_audited = true;
}

__attribute__((visibility("default"))) void exo_rt_audit_end() {
  t_audited = false;
  const double seconds = static_cast<double>(now_ns() - g_begin_ns) / 1e9;
  char sites[1024] = "";
  const int used = g_sites_used.load() < kSites ? g_sites_used.load() : kSites;
  for (int i = 0; i < used; ++i)
    append_site(sites, sizeof sites, g_site[i].load(), g_site_kind[i].load());
  char line[1400];
  const int n =
      std::snprintf(line, sizeof line,
                    "rt_audit service=%s pid=%d audited_s=%.2f allocations=%" PRIu64
                    " bytes=%" PRIu64 " frees=%" PRIu64 " locks=%" PRIu64 " sites=%s\n",
                    g_service, static_cast<int>(getpid()), seconds, g_allocations.load(),
                    g_bytes.load(), g_frees.load(), g_locks.load(), used == 0 ? "-" : sites);
  if (n <= 0) return;
  const auto len =
      static_cast<std::size_t>(n) < sizeof line ? static_cast<std::size_t>(n) : sizeof line - 1;
  (void)!write(STDERR_FILENO, line, len);
  if (const char* path = getenv("EXO_RT_AUDIT_FILE"); path != nullptr && *path != '\0') {
    const int fd = open(path, O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (fd >= 0) {
      (void)!write(fd, line, len);  // one write with O_APPEND: lines of processes do not mix
      close(fd);
    }
  }
}

void* malloc(std::size_t size) {
  note(kAlloc, __builtin_return_address(0), size);
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  note(kAlloc, __builtin_return_address(0), n * size);
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  note(kAlloc, __builtin_return_address(0), size);
  return __libc_realloc(p, size);
}
void* memalign(std::size_t alignment, std::size_t size) {
  note(kAlloc, __builtin_return_address(0), size);
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  note(kAlloc, __builtin_return_address(0), size);
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  note(kAlloc, __builtin_return_address(0), size);
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return 12;  // ENOMEM
  *out = p;
  return 0;
}
void* valloc(std::size_t size) {
  note(kAlloc, __builtin_return_address(0), size);
  return __libc_valloc(size);
}
void* pvalloc(std::size_t size) {
  note(kAlloc, __builtin_return_address(0), size);
  return __libc_pvalloc(size);
}
void free(void* p) {
  if (p != nullptr) note(kFree, __builtin_return_address(0), 0);
  __libc_free(p);
}

int pthread_mutex_lock(pthread_mutex_t* m) {
  if (real_mutex_lock == nullptr) resolve();
  note(kLock, __builtin_return_address(0), 0);
  return real_mutex_lock(m);
}
int pthread_mutex_timedlock(pthread_mutex_t* m, const timespec* t) {
  if (real_mutex_timedlock == nullptr) resolve();
  note(kLock, __builtin_return_address(0), 0);
  return real_mutex_timedlock(m, t);
}
int pthread_rwlock_rdlock(pthread_rwlock_t* l) {
  if (real_rdlock == nullptr) resolve();
  note(kLock, __builtin_return_address(0), 0);
  return real_rdlock(l);
}
int pthread_rwlock_wrlock(pthread_rwlock_t* l) {
  if (real_wrlock == nullptr) resolve();
  note(kLock, __builtin_return_address(0), 0);
  return real_wrlock(l);
}

}  // extern "C"
