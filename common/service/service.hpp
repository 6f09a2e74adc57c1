#pragma once
/// The lifecycle every executable follows (after ros2_control's lifecycle nodes):
///
///   load_config()  parse the YAML into typed settings; throw config::ConfigError on bad input
///   configure()    size every buffer, create DDS entities, open sockets (not real-time)
///   activate()     last step before the loop (start helper threads)
///   update()       one cycle on the real-time thread: noexcept, no allocation, no text logging
///   shutdown()     release everything; the machine must be left in its safe state
///
/// `run_service()` (runner.hpp) drives it: command line, logging, DDS participant, the status
/// thread, signals and exit codes.

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "config/config.hpp"
#include "dds/participant.hpp"
#include "dds/rt_endpoints.hpp"
#include "dds/wakeup.hpp"
#include "logging/rt_log.hpp"
#include "rt/rt_settings.hpp"
#include "service/status_board.hpp"

namespace exo::service {

/// How the real-time thread runs update().
struct LoopSpec {
  enum class Kind {
    kEvent,     ///< wait for Context::wakeup (or an extra fd) at most `timeout_ns`, then update()
    kPeriodic,  ///< call update() every `period_ns` on absolute deadlines
  };
  Kind kind = Kind::kEvent;
  std::int64_t period_ns = 1'000'000;     ///< kPeriodic: the period; also the nominal for jitter
  std::int64_t timeout_ns = 100'000'000;  ///< kEvent: longest wait before update() runs anyway
  std::vector<int> extra_fds;             ///< kEvent: more fds that wake the loop (e.g. CAN)
  std::int64_t budget_ns = 0;             ///< work time above which a cycle is an overrun (0: none)
};

/// A command-line option a service adds to the common ones.
struct ExtraOption {
  std::string name;      ///< without the leading "--"
  std::string arg_name;  ///< empty: a flag without value
  std::string help;
};

/// What configure() gets from the runner.
struct Context {
  std::shared_ptr<spdlog::logger> logger;
  dds::Participant* participant = nullptr;  ///< null when the service runs without DDS (tests)
  StatusBoard* status = nullptr;
  logging::RtLog* rt_log = nullptr;
  dds::Wakeup* wakeup = nullptr;              ///< signal it to wake an event loop
  dds::PublisherThread* publisher = nullptr;  ///< writes what RtWriters queue
  /// Counts SIGUSR2 "operator requests" (e.g. exo_can_io: fault reset and re-arm); the service
  /// polls it in update(). Incremented by the runner's signal thread.
  const std::atomic<std::uint64_t>* operator_requests = nullptr;
  std::map<std::string, std::string> options;  ///< extra options given on the command line
  std::string config_file;                     ///< "" when running on defaults
};

class Service {
 public:
  virtual ~Service() = default;

  /// Reads the service's own sections of the document (the common sections log, rt, dds and
  /// status are read by the runner). Throws config::ConfigError for bad values; must not touch
  /// DDS, files or devices. `options` are the extra command-line options given.
  virtual void load_config(const config::Node& root,
                           const std::map<std::string, std::string>& options) = 0;
  /// Creates DDS entities and sizes buffers. Throws std::runtime_error on failure (exit 1).
  virtual void configure(Context& ctx) = 0;
  /// How the real-time loop runs; called after configure().
  virtual LoopSpec loop_spec() const = 0;
  /// Called once before the loop starts. Throws std::runtime_error on failure.
  virtual void activate() {}
  /// One cycle on the real-time thread. Returns the source stamp of the data processed (for the
  /// latency statistics), or -1 when there was nothing to do. Real-time: noexcept, no
  /// allocation, no text logging (use Context::rt_log).
  virtual std::int64_t update(std::int64_t now_ns) noexcept = 0;
  /// Called on the status thread at every status period, before ServiceStatus is published
  /// (e.g. to log a summary). Not real-time.
  virtual void report() {}
  /// Releases everything; leaves the machine safe. Called once, also after a failure.
  virtual void shutdown() noexcept {}
  /// kKeepRunning, or the exit code the service asks the runner to stop with (0: done, 1:
  /// failed). Checked after every cycle. Real-time safe.
  static constexpr int kKeepRunning = -1;
  virtual int exit_request() const noexcept { return kKeepRunning; }
  /// Work that needs no DDS and ends the process (exo_learner --train-from): called after
  /// load_config() and the logger, before the participant exists. A value is the exit code and
  /// the runner returns it at once (no participant, no loop); nullopt runs the service as
  /// usual. Throws std::runtime_error on failure (exit 1, logged).
  virtual std::optional<int> run_without_dds(const std::shared_ptr<spdlog::logger>& /*logger*/) {
    return std::nullopt;
  }
  /// A listener for the participant's discovery events, given to it at creation (exo_monitor);
  /// null for the services. Called before configure().
  virtual dds::fdds::DomainParticipantListener* participant_listener() { return nullptr; }
};

/// Static description of an executable for --help and --version.
struct ServiceInfo {
  std::string name;         ///< executable name, e.g. exo_can_io
  std::string summary;      ///< one line: what it does
  std::string config_help;  ///< the service's own config keys, with defaults and units
  std::vector<ExtraOption> options;
};

}  // namespace exo::service
