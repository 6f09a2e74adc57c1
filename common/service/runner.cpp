#include "service/runner.hpp"

#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <optional>
#include <sstream>
#include <thread>

#include "logging/logging.hpp"
#include "rt/clock.hpp"
#include "rt/loop_stats.hpp"
#include "rt/periodic_loop.hpp"
#include "rt/rt_audit.hpp"
#include "service/status_publisher.hpp"
#include "service/systemd_notify.hpp"

#ifndef EXO_VERSION
#define EXO_VERSION "0"
#endif

namespace exo::service {

CommonConfig CommonConfig::from_config(const config::Node& root, const std::string& service_name) {
  CommonConfig c;
  if (auto n = root.child_if("log")) c.log = logging::LogConfig::from_config(*n);
  if (auto n = root.child_if("rt")) c.rt = rt::RtSettings::from_config(*n);
  if (auto n = root.child_if("dds")) {
    c.dds = dds::DdsConfig::from_config(*n, service_name);
  } else {
    c.dds = dds::DdsConfig::from_config(config::Document::empty().root(), service_name);
  }
  if (auto n = root.child_if("status")) {
    c.status_period_s = n->get_or_in("period_s", c.status_period_s, 0.05, 60.0);
  }
  return c;
}

std::string help_text(const ServiceInfo& info) {
  std::ostringstream o;
  o << "Usage: " << info.name << " [--config FILE] [--log-level LEVEL] [options]\n\n"
    << info.summary << "\n\n"
    << "Options:\n"
    << "  --help               print this text and exit 0\n"
    << "  --version            print the version and exit 0\n"
    << "  --config FILE        YAML configuration (without it every key takes its default)\n"
    << "  --site FILE          the site file the host's services share (dds, log, rt, status\n"
    << "                       ...): fills in what --config leaves out; a key set in both\n"
    << "                       must agree (exit 2). As `site: FILE` in the config file\n"
    << "  --log-level LEVEL    trace, debug, info, warn, error, critical or off; overrides "
       "log.level\n";
  for (const ExtraOption& opt : info.options) {
    std::string flag = "--" + opt.name + (opt.arg_name.empty() ? "" : " " + opt.arg_name);
    if (flag.size() < 21) flag.resize(21, ' ');
    o << "  " << flag << opt.help << "\n";
  }
  o << "\nConfiguration sections common to every service:\n"
    << "  log:    level (info), format (text | json), file (\"\": stderr only)\n"
    << "  rt:     fifo_priority (0 = SCHED_OTHER, 1..98) of the real-time thread,\n"
    << "          io_fifo_priority (0; below fifo_priority) of the publisher thread and of\n"
    << "          Fast DDS's own threads, cpu_affinity ([] = any), lock_memory (false),\n"
    << "          prefault_stack_kib (64); each falls back with one warning if refused\n"
    << "  dds:    domain_id (0), participant_name (the service name), transport (shm | udp |\n"
    << "          both | profile; shm), profile_file, profile_name, shm_segment_kib (2048),\n"
    << "          udp_interfaces ([]), initial_peers ([]), discovery_server (\"ip:port\"),\n"
    << "          participant_lease_s (5), network_wait_s (30: without udp_interfaces, a UDP\n"
    << "          participant with a remote peer or server waits this long at start for a\n"
    << "          running non-loopback interface, then fails), qos: {realtime|state|records|\n"
    << "          status: {deadline_ms,\n"
    << "          liveliness_lease_ms, history_depth, data_sharing (off | on)}}\n"
    << "          FASTRTPS_DEFAULT_PROFILES_FILE is honoured by Fast DDS itself.\n"
    << "  status: period_s (1.0): ServiceStatus publication period\n";
  if (!info.config_help.empty()) o << "\n" << info.name << " configuration:\n" << info.config_help;
  o << "\nUnknown keys, wrong types and out-of-range values are refused.\n"
    << "Signals: SIGINT, SIGTERM stop cleanly; SIGUSR2 is an operator request\n"
    << "         (what it does, if anything, is said in the service's section above).\n"
    << "Exit codes: 0 clean shutdown (SIGINT or SIGTERM), 1 run-time failure,\n"
    << "            2 bad command line or configuration (one line naming the key).\n";
  return o.str();
}

namespace {

struct Args {
  std::string config_file;
  std::string site_file;  // --site
  std::optional<std::string> log_level;
  std::map<std::string, std::string> options;
  bool help = false;
  bool version = false;
};

// Returns an error line, or "" when the command line is fine.
std::string parse_args(int argc, char** argv, const ServiceInfo& info, Args& out) {
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    std::string value;
    bool has_inline = false;
    if (a.rfind("--", 0) == 0) {
      const auto eq = a.find('=');
      if (eq != std::string::npos) {
        value = a.substr(eq + 1);
        a = a.substr(0, eq);
        has_inline = true;
      }
    }
    auto need_value = [&](const std::string& name) -> std::optional<std::string> {
      if (has_inline) return value;
      if (i + 1 >= argc) return std::nullopt;
      (void)name;
      return std::string(argv[++i]);
    };
    if (a == "--help" || a == "-h") {
      out.help = true;
    } else if (a == "--version") {
      out.version = true;
    } else if (a == "--config") {
      auto v = need_value(a);
      if (!v) return "--config needs a file";
      out.config_file = *v;
    } else if (a == "--site") {
      auto v = need_value(a);
      if (!v) return "--site needs a file";
      out.site_file = *v;
    } else if (a == "--log-level") {
      auto v = need_value(a);
      if (!v) return "--log-level needs a level";
      out.log_level = *v;
    } else {
      bool known = false;
      for (const ExtraOption& opt : info.options) {
        if (a != "--" + opt.name) continue;
        known = true;
        if (opt.arg_name.empty()) {
          if (has_inline) return a + " takes no value";
          out.options[opt.name] = "true";
        } else {
          auto v = need_value(a);
          if (!v) return a + " needs " + opt.arg_name;
          out.options[opt.name] = *v;
        }
      }
      if (!known) return "unknown argument '" + a + "' (see --help)";
    }
  }
  return "";
}

// Waits for SIGINT/SIGTERM with sigwait(): no work at all happens in a signal handler.
class SignalWatcher {
 public:
  SignalWatcher(std::atomic<bool>& stop, dds::Wakeup& wakeup, std::atomic<std::uint64_t>& requests)
      : stop_(stop), wakeup_(wakeup), requests_(requests) {
    thread_ = std::thread([this] { run(); });
  }
  ~SignalWatcher() {
    done_.store(true);
    pthread_kill(thread_.native_handle(), SIGUSR1);  // unblocks sigwait
    thread_.join();
  }
  int signal_received() const { return signal_.load(); }

 private:
  void run() {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    sigaddset(&set, SIGUSR1);
    sigaddset(&set, SIGUSR2);
    while (!done_.load()) {
      int sig = 0;
      if (sigwait(&set, &sig) != 0) continue;
      if (sig == SIGINT || sig == SIGTERM) {
        signal_.store(sig);
        stop_.store(true);
        wakeup_.signal();
      } else if (sig == SIGUSR2) {
        requests_.fetch_add(1);
        wakeup_.signal();
      }
    }
  }
  std::atomic<bool>& stop_;
  dds::Wakeup& wakeup_;
  std::atomic<std::uint64_t>& requests_;
  std::atomic<bool> done_{false};
  std::atomic<int> signal_{0};
  std::thread thread_;
};

}  // namespace

int run_service(int argc, char** argv, const ServiceInfo& info, Service& service) {
  // Block the stop signals in every thread (threads inherit the mask); SignalWatcher takes them.
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGUSR1);
  sigaddset(&set, SIGUSR2);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);

  Args args;
  if (const std::string err = parse_args(argc, argv, info, args); !err.empty()) {
    std::fprintf(stderr, "%s: %s\n", info.name.c_str(), err.c_str());
    return kExitBadConfig;
  }
  if (args.help) {
    std::fputs(help_text(info).c_str(), stdout);
    return kExitOk;
  }
  if (args.version) {
    std::printf("%s %s\n", info.name.c_str(), EXO_VERSION);
    return kExitOk;
  }
  std::optional<spdlog::level::level_enum> level_override;
  if (args.log_level) {
    level_override = logging::parse_level(*args.log_level);
    if (!level_override) {
      std::fprintf(
          stderr,
          "%s: --log-level: '%s' is not one of: trace, debug, info, warn, error, critical, off\n",
          info.name.c_str(), args.log_level->c_str());
      return kExitBadConfig;
    }
  }

  CommonConfig common;
  try {
    config::Document doc = args.config_file.empty() ? config::Document::empty()
                                                    : config::Document::load_file(args.config_file);
    if (!args.site_file.empty()) doc.add_site(args.site_file, "--site");
    common = CommonConfig::from_config(doc.root(), info.name);
    service.load_config(doc.root(), args.options);
    doc.finish();
  } catch (const config::ConfigError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return kExitBadConfig;
  }

  std::shared_ptr<spdlog::logger> logger;
  try {
    logger = logging::setup_logging(info.name, common.log, level_override);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "config error: %s: log.file: cannot open: %s\n",
                 args.config_file.empty() ? "<defaults>" : args.config_file.c_str(), e.what());
    return kExitBadConfig;
  }

  try {
    if (const std::optional<int> code = service.run_without_dds(logger)) {
      logger->flush();
      return *code;
    }
  } catch (const std::exception& e) {
    logger->error("event=failed reason=\"{}\"", e.what());
    logger->flush();
    return kExitFailure;
  }

  StatusBoard board;
  logging::RtLog rt_log;
  dds::Wakeup wakeup;
  dds::PublisherThread publisher;
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> operator_requests{0};
  SignalWatcher signals(stop, wakeup, operator_requests);
  std::unique_ptr<dds::Participant> participant;
  std::unique_ptr<StatusPublisher> status;
  int exit_code = kExitOk;
  bool configured = false;

  // Fast DDS's own threads (shared-memory and UDP receive, events) are created with the
  // participant and its endpoints and inherit this thread's policy. Each real-time hop passes
  // through one of them (the listener that feeds an RtReader), so under load a SCHED_OTHER
  // receive thread, not the loop, is what makes the chain late. With io_fifo_priority set they
  // run SCHED_FIFO at that priority (below the loop's); the main thread drops back to
  // SCHED_OTHER before the status and publisher threads start (the publisher sets its own).
  bool dds_threads_fifo = false;
  if (common.rt.io_fifo_priority > 0) {
    sched_param p{};
    p.sched_priority = common.rt.io_fifo_priority;
    dds_threads_fifo = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p) == 0;
    if (!dds_threads_fifo) {
      logger->warn("event=rt_fallback reason=\"SCHED_FIFO refused for the DDS threads\"");
    }
  }
  auto drop_to_normal_scheduling = [&] {
    if (!dds_threads_fifo) return;
    sched_param p{};
    p.sched_priority = 0;
    (void)pthread_setschedparam(pthread_self(), SCHED_OTHER, &p);
  };

  try {
    participant = std::make_unique<dds::Participant>(common.dds, service.participant_listener());
    logger->info("event=starting version={} config={} {}", EXO_VERSION,
                 args.config_file.empty() ? "<defaults>" : args.config_file,
                 participant->describe());
    Context ctx;
    ctx.logger = logger;
    ctx.participant = participant.get();
    ctx.status = &board;
    ctx.rt_log = &rt_log;
    ctx.wakeup = &wakeup;
    ctx.publisher = &publisher;
    ctx.operator_requests = &operator_requests;
    ctx.options = args.options;
    ctx.config_file = args.config_file;
    service.configure(ctx);
    configured = true;
    board.set_state(State::kConfigured);
    status = std::make_unique<StatusPublisher>(*participant, board, info.name);
    drop_to_normal_scheduling();
    publisher.start(common.rt.io_fifo_priority);
    if (common.rt.io_fifo_priority > 0 && !publisher.fifo_applied()) {
      logger->warn("event=rt_fallback reason=\"SCHED_FIFO refused for the publisher thread\"");
    }
    service.activate();
  } catch (const config::ConfigError& e) {
    drop_to_normal_scheduling();
    // A value that is only found wrong when used (a file named in the config, say).
    std::fprintf(stderr, "%s\n", e.what());
    logger->error("event=config_error {}", e.what());
    publisher.stop();
    if (configured) service.shutdown();
    return kExitBadConfig;
  } catch (const std::exception& e) {
    drop_to_normal_scheduling();
    logger->error("event=start_failed reason=\"{}\"", e.what());
    publisher.stop();
    if (configured) service.shutdown();
    return kExitFailure;
  }

  // Status thread: drains the real-time log and publishes ServiceStatus.
  std::atomic<bool> status_stop{false};
  std::thread status_thread([&] {
    const auto period_ns = static_cast<std::int64_t>(common.status_period_s * 1e9);
    std::int64_t next = rt::now_ns();
    while (!status_stop.load()) {
      rt_log.drain(*logger);
      if (rt::now_ns() >= next) {
        try {
          service.report();
          status->publish();
        } catch (const std::exception& e) {
          logger->warn("event=status_failed reason=\"{}\"", e.what());
        }
        next += period_ns;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    rt_log.drain(*logger);
  });

  // The real-time thread is this one; its settings are applied after the helper threads exist,
  // so they do not inherit SCHED_FIFO.
  const rt::RtApplyReport rt_report = apply_rt_settings(common.rt);
  for (const std::string& w : rt_report.warnings)
    logger->warn("event=rt_fallback reason=\"{}\"", w);

  const LoopSpec spec = service.loop_spec();
  board.set_state(State::kActive);
  logger->info("event=active loop={} period_us={} fifo={} dds_threads_fifo={} locked={}",
               spec.kind == LoopSpec::Kind::kPeriodic ? "periodic" : "event", spec.period_ns / 1000,
               rt_report.fifo_applied, dds_threads_fifo, rt_report.memory_locked);
  // A Type=notify unit (deploy/systemd/) counts the service started from here.
  if (std::string why; !notify_systemd("READY=1\nSTATUS=active", &why)) {
    logger->warn("event=systemd_notify_failed reason=\"{}\"", why);
  }

  rt::LoopStats stats(spec.kind == LoopSpec::Kind::kPeriodic ? spec.period_ns : 0, spec.budget_ns);
  std::int64_t last_publish = rt::now_ns();
  auto after_cycle = [&](std::int64_t start, std::int64_t source) {
    const std::int64_t end = rt::now_ns();
    if (source >= 0) stats.on_cycle(start, end, source);
    if (end - last_publish >= 100 * rt::kNsPerMs) {
      board.loop().store(stats.summary());
      last_publish = end;
    }
    if (const int code = service.exit_request(); code != Service::kKeepRunning) {
      exit_code = code;
      stop.store(true);
    }
  };

  // From here to the end of the loop nothing may allocate or lock (checked by the audit tool,
  // tests/tools/rt_audit_preload.cpp, when it is preloaded).
  rt::audit_thread_begin(info.name.c_str());
  if (spec.kind == LoopSpec::Kind::kPeriodic) {
    rt::PeriodicLoop loop(spec.period_ns);
    loop.run(stop, [&](std::int64_t start) noexcept {
      const std::int64_t source = service.update(start);
      after_cycle(start, source);
      return source >= 0 ? source : start;
    });
  } else {
    const int fd0 = spec.extra_fds.size() > 0 ? spec.extra_fds[0] : wakeup.fd();
    const int fd1 = spec.extra_fds.size() > 1 ? spec.extra_fds[1] : wakeup.fd();
    while (!stop.load(std::memory_order_relaxed)) {
      (void)dds::Wakeup::wait_any({wakeup.fd(), fd0, fd1}, spec.timeout_ns);
      wakeup.drain();
      if (stop.load(std::memory_order_relaxed)) break;
      const std::int64_t start = rt::now_ns();
      after_cycle(start, service.update(start));
    }
  }

  rt::audit_thread_end();
  board.set_state(State::kStopping);
  const int sig = signals.signal_received();
  logger->info("event=stopping signal={} exit_code={} cycles={}",
               sig == 0 ? "none" : strsignal(sig), exit_code, stats.summary().cycles);
  (void)notify_systemd("STOPPING=1");
  try {
    status->publish();
  } catch (const std::exception&) {
  }
  status_stop.store(true);
  status_thread.join();
  publisher.stop();  // writes what is still queued; RtWriters die in shutdown()
  service.shutdown();
  status.reset();
  participant.reset();
  logger->info("event=stopped exit_code={}", exit_code);
  logger->flush();
  return exit_code;
}

}  // namespace exo::service
