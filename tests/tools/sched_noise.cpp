// sched_noise: takes the CPUs away from everything else in short random bursts, to reproduce
// on a quiet machine what a loaded CI virtual machine does to the real-time loop (p99
// latencies of several ms in its runs, against under 1 ms here when the machine is quiet).
//
// One thread per CPU, pinned to it, SCHED_FIFO at a priority above every service's (99 by
// default): it sleeps a random gap, then spins a random burst. While it spins, nothing of
// lower priority runs on that CPU, which is what a hypervisor's steal time or a noisy
// neighbour looks like from inside.
//
//   sched_noise [--burst-ms MIN:MAX] [--gap-ms MIN:MAX] [--priority P] [--seconds S]
//
// Runs until SIGINT/SIGTERM or --seconds. Prints one line at the end: bursts and the share of
// CPU time it took.
#include <pthread.h>
#include <sched.h>
#include <time.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <thread>
#include <vector>

namespace {

std::atomic<bool> g_stop{false};

void on_signal(int) { g_stop.store(true); }

std::int64_t now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

struct Range {
  double lo, hi;
};

bool parse_range(const char* text, Range& r) {
  char* end = nullptr;
  r.lo = std::strtod(text, &end);
  if (end == text || *end != ':') return false;
  const char* second = end + 1;
  r.hi = std::strtod(second, &end);
  return end != second && *end == '\0' && r.lo >= 0.0 && r.hi >= r.lo;
}

int usage(const char* why) {
  if (why != nullptr) std::fprintf(stderr, "sched_noise: %s\n", why);
  std::fprintf(why != nullptr ? stderr : stdout,
               "usage: sched_noise [--burst-ms MIN:MAX] [--gap-ms MIN:MAX] [--priority P] "
               "[--seconds S]\n"
               "  one SCHED_FIFO thread per CPU spins bursts of MIN..MAX ms (default 1:4) "
               "after gaps of\n"
               "  MIN..MAX ms (default 20:60), at priority P (default 99); until SIGINT or S "
               "seconds\n");
  return why != nullptr ? 2 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  Range burst{1.0, 4.0}, gap{20.0, 60.0};
  int priority = 99;
  double seconds = 0.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") return usage(nullptr);
    if (i + 1 >= argc) return usage(("missing value after " + a).c_str());
    const char* v = argv[++i];
    if (a == "--burst-ms") {
      if (!parse_range(v, burst)) return usage("--burst-ms wants MIN:MAX in ms");
    } else if (a == "--gap-ms") {
      if (!parse_range(v, gap) || gap.hi <= 0.0) return usage("--gap-ms wants MIN:MAX in ms");
    } else if (a == "--priority") {
      priority = std::atoi(v);
      if (priority < 1 || priority > 99) return usage("--priority wants 1..99");
    } else if (a == "--seconds") {
      seconds = std::strtod(v, nullptr);
      if (!(seconds > 0.0)) return usage("--seconds wants a positive number");
    } else {
      return usage(("unknown argument " + a).c_str());
    }
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  const unsigned cpus = std::max(1u, std::thread::hardware_concurrency());
  std::atomic<std::int64_t> busy_ns{0}, bursts{0};
  const std::int64_t start = now_ns();
  const std::int64_t end = seconds > 0.0 ? start + static_cast<std::int64_t>(seconds * 1e9) : 0;
  std::vector<std::thread> threads;
  bool fifo_ok = true;
  for (unsigned cpu = 0; cpu < cpus; ++cpu) {
    threads.emplace_back([&, cpu] {
      std::mt19937_64 rng(0x5eed + cpu);
      std::uniform_real_distribution<double> burst_ms(burst.lo, burst.hi), gap_ms(gap.lo, gap.hi);
      while (!g_stop.load() && (end == 0 || now_ns() < end)) {
        const auto sleep_ns = static_cast<std::int64_t>(gap_ms(rng) * 1e6);
        const timespec ts{static_cast<time_t>(sleep_ns / 1'000'000'000),
                          static_cast<long>(sleep_ns % 1'000'000'000)};
        nanosleep(&ts, nullptr);
        const std::int64_t t0 = now_ns();
        const auto spin_ns = static_cast<std::int64_t>(burst_ms(rng) * 1e6);
        while (now_ns() - t0 < spin_ns) {
        }
        busy_ns.fetch_add(now_ns() - t0);
        bursts.fetch_add(1);
      }
    });
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    pthread_setaffinity_np(threads.back().native_handle(), sizeof set, &set);
    sched_param p{};
    p.sched_priority = priority;
    if (pthread_setschedparam(threads.back().native_handle(), SCHED_FIFO, &p) != 0) fifo_ok = false;
  }
  if (!fifo_ok) {
    std::fprintf(stderr,
                 "sched_noise: SCHED_FIFO refused (needs root or CAP_SYS_NICE); the bursts "
                 "run at normal priority and barely disturb real-time threads\n");
  }
  for (std::thread& t : threads) t.join();
  const double wall = static_cast<double>(now_ns() - start);
  std::printf("sched_noise: %lld bursts, %.1f %% of %u CPUs' time\n",
              static_cast<long long>(bursts.load()),
              100.0 * static_cast<double>(busy_ns.load()) / (wall * cpus), cpus);
  return 0;
}
