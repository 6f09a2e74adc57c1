// The host's own wake-up latency at 1 kHz: one SCHED_FIFO thread sleeping to absolute 1 ms
// deadlines (clock_nanosleep, as the services' periodic loops do) and recording how late it
// wakes. No DDS, no services: the floor under every deadline figure of the loop. Optionally with
// a SCHED_IDLE spinner per CPU (--idle-spinners), which keeps the vCPUs from halting: on a VM
// the wake-up of a halted vCPU goes through the hypervisor (docs/performance.md).
//
//   bench_timer_jitter [--seconds S (20)] [--priority P (80; 0 = SCHED_OTHER)] [--idle-spinners]
//
// Prints the percentiles of the lateness and how many wake-ups were later than 1, 3 and 10 ms
// (3 ms is the real-time topics' DDS deadline).

#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "rt/clock.hpp"
#include "rt/latency_histogram.hpp"

namespace {

void usage(std::FILE* out) {
  std::fprintf(out,
               "usage: bench_timer_jitter [--seconds S] [--priority P] [--idle-spinners]\n"
               "  --seconds S        measurement time (default 20)\n"
               "  --priority P       SCHED_FIFO priority 1..98 of the sleeper, 0 = SCHED_OTHER "
               "(default 80)\n"
               "  --idle-spinners    one SCHED_IDLE busy thread per CPU during the run\n");
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 20.0;
  int priority = 80;
  bool spinners = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--seconds" && i + 1 < argc) {
      seconds = std::atof(argv[++i]);
    } else if (a == "--priority" && i + 1 < argc) {
      priority = std::atoi(argv[++i]);
    } else if (a == "--idle-spinners") {
      spinners = true;
    } else if (a == "--help" || a == "-h") {
      usage(stdout);
      return 0;
    } else {
      std::fprintf(stderr, "bench_timer_jitter: unknown argument '%s'\n", a.c_str());
      usage(stderr);
      return 2;
    }
  }
  if (!(seconds > 0.0) || priority < 0 || priority > 98) {
    std::fprintf(stderr, "bench_timer_jitter: --seconds must be > 0 and --priority 0..98\n");
    return 2;
  }

  std::atomic<bool> stop{false};
  std::vector<std::thread> spin;
  if (spinners) {
    const long cpus = sysconf(_SC_NPROCESSORS_ONLN);
    for (long c = 0; c < cpus; ++c) {
      spin.emplace_back([&stop, c] {
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(static_cast<int>(c), &set);
        (void)pthread_setaffinity_np(pthread_self(), sizeof set, &set);
        sched_param p{};
        (void)pthread_setschedparam(pthread_self(), SCHED_IDLE, &p);
        while (!stop.load(std::memory_order_relaxed)) {
        }
      });
    }
  }

  bool fifo = false;
  if (priority > 0) {
    sched_param p{};
    p.sched_priority = priority;
    fifo = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p) == 0;
    if (!fifo) std::fprintf(stderr, "bench_timer_jitter: SCHED_FIFO refused, SCHED_OTHER used\n");
  }

  exo::rt::LatencyHistogram late;
  const std::int64_t period = 1'000'000;
  const auto cycles = static_cast<std::int64_t>(seconds * 1000.0);
  std::int64_t over1 = 0, over3 = 0, over10 = 0;
  std::int64_t deadline = exo::rt::now_ns() + period;
  for (std::int64_t i = 0; i < cycles; ++i) {
    exo::rt::sleep_until_ns(deadline);
    const std::int64_t l = exo::rt::now_ns() - deadline;
    late.record(l);
    over1 += l > 1'000'000 ? 1 : 0;
    over3 += l > 3'000'000 ? 1 : 0;
    over10 += l > 10'000'000 ? 1 : 0;
    deadline += period;
    // After a long stall, start again from now rather than firing a burst of late cycles.
    const std::int64_t now = exo::rt::now_ns();
    if (now > deadline + 10 * period) deadline = now + period;
  }
  stop.store(true);
  for (auto& t : spin) t.join();

  std::printf(
      "{\"bench\":\"timer_jitter\",\"seconds\":%.1f,\"policy\":\"%s\",\"priority\":%d,"
      "\"idle_spinners\":%s,\"wakeups\":%llu,\"late_p50_us\":%.1f,\"late_p99_us\":%.1f,"
      "\"late_p999_us\":%.1f,\"late_max_us\":%.1f,\"over_1ms\":%lld,\"over_3ms\":%lld,"
      "\"over_10ms\":%lld}\n",
      seconds, fifo ? "SCHED_FIFO" : "SCHED_OTHER", fifo ? priority : 0,
      spinners ? "true" : "false", static_cast<unsigned long long>(late.count()),
      exo::rt::ns_to_us(late.quantile_ns(0.5)), exo::rt::ns_to_us(late.quantile_ns(0.99)),
      exo::rt::ns_to_us(late.quantile_ns(0.999)), exo::rt::ns_to_us(late.max_ns()),
      static_cast<long long>(over1), static_cast<long long>(over3), static_cast<long long>(over10));
  return 0;
}
