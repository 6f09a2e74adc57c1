/// exo_monitor: watches the system over DDS the way `ros2 topic` does (list, echo, hz) plus the
/// services' own status table and the chain's latency. It is an ordinary participant: run it on
/// any host of the domain with the same `dds:` section as the services there.

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <map>
#include <string>
#include <vector>

#include "command_line.hpp"
#include "dds/endpoints.hpp"
#include "discovery.hpp"
#include "exo_types/service_statusPubSubTypes.h"
#include "rt/clock.hpp"
#include "sample_text.hpp"
#include "service/runner.hpp"
#include "topic_tap.hpp"

namespace exo::monitor {
namespace {

enum class Command { kStream, kStatus, kList, kEcho, kHz, kLatency };

constexpr std::int64_t kSecondNs = 1'000'000'000;

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  const auto k = static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size()))) - 1;
  const std::size_t i = std::min(v.size() - 1, k);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(i), v.end());
  return v[i];
}

std::string state_cell(const exo::ServiceStatus& s) { return to_string(s.state()); }

class MonitorService final : public service::Service {
 public:
  MonitorService(Command command, std::string topic)
      : command_(command), topic_name_(std::move(topic)) {}

  void load_config(const config::Node& root,
                   const std::map<std::string, std::string>& options) override {
    if (auto n = root.child_if("monitor")) {
      json_ = n->get_or("json", json_);
      counters_ = n->get_or("counters", counters_);
    }
    if (options.count("json") != 0) json_ = true;
    if (options.count("counters") != 0) counters_ = true;
    if (auto it = options.find("service"); it != options.end()) only_ = it->second;
    duration_s_ = number_option(options, "duration", command_ == Command::kList ? 3.0 : 0.0, 0.0,
                                1e7, false, "a number of seconds >= 0 (0: until SIGINT)");
    count_ = static_cast<std::uint64_t>(
        number_option(options, "count", 0.0, 0.0, 1e12, true, "a whole number >= 0 (0: no limit)"));
    window_ = static_cast<std::size_t>(
        number_option(options, "window", 1000.0, 2.0, 1e7, true, "a whole number >= 2"));
    if (command_ == Command::kEcho || command_ == Command::kHz) {
      topic_ = find_topic(topic_name_);
      if (topic_ == nullptr) {
        std::string names;
        for (const TopicInfo& t : known_topics()) names += std::string(" ") + t.name;
        throw config::ConfigError("<command line>", "TOPIC",
                                  "'" + topic_name_ + "' is not a topic of the system:" + names);
      }
    }
  }

  dds::fdds::DomainParticipantListener* participant_listener() override { return &discovery_; }

  void configure(service::Context& ctx) override {
    std::setvbuf(stdout, nullptr, _IOLBF, 0);
    own_prefix_ = guid_prefix(*ctx.participant);
    start_ns_ = rt::now_ns();
    next_report_ns_ = start_ns_ + kSecondNs;
    switch (command_) {
      case Command::kStream:
      case Command::kStatus:
        status_ = std::make_unique<dds::Reader<exo::ServiceStatusPubSubType>>(
            *ctx.participant, dds::topics::kServiceStatus, dds::TopicClass::kStatus, ctx.wakeup);
        break;
      case Command::kList:
        break;
      case Command::kEcho:
        taps_.push_back(make_tap(*topic_, *ctx.participant,
                                 json_ ? TapFormat::kJson : TapFormat::kText, ctx.wakeup));
        tap_topics_.push_back(topic_);
        break;
      case Command::kHz:
        taps_.push_back(make_tap(*topic_, *ctx.participant, TapFormat::kNone, nullptr));
        tap_topics_.push_back(topic_);
        break;
      case Command::kLatency:
        for (const TopicInfo& t : known_topics()) {
          if (!t.stamped) continue;
          taps_.push_back(make_tap(t, *ctx.participant, TapFormat::kNone, nullptr));
          tap_topics_.push_back(&t);
        }
        break;
    }
    tty_ = isatty(STDOUT_FILENO) == 1;
  }

  service::LoopSpec loop_spec() const override {
    service::LoopSpec s;
    s.kind = service::LoopSpec::Kind::kEvent;
    s.timeout_ns = 100'000'000;
    return s;
  }

  // Not a real-time service: allocating and printing here is fine (its loop thread is only
  // the runner's event loop).
  std::int64_t update(std::int64_t now_ns) noexcept override {
    try {
      step(now_ns);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "exo_monitor: %s\n", e.what());
      exit_code_ = service::kExitFailure;
    }
    return -1;
  }

  int exit_request() const noexcept override { return exit_code_; }

  // The readers go before the participant does (the runner deletes it after this).
  void shutdown() noexcept override {
    taps_.clear();
    status_.reset();
  }

 private:
  static std::string guid_prefix(dds::Participant& p) {
    std::ostringstream o;
    o << p.get()->guid().guidPrefix;
    return o.str();
  }

  void finish() { exit_code_ = service::kExitOk; }

  void step(std::int64_t now_ns) {
    const bool over =
        duration_s_ > 0 && now_ns - start_ns_ >= static_cast<std::int64_t>(duration_s_ * 1e9);
    switch (command_) {
      case Command::kStream:
        while (status_->take(sample_)) print_status_line(sample_);
        break;
      case Command::kStatus:
        while (status_->take(sample_)) keep_status(sample_, now_ns);
        if (now_ns >= next_report_ns_ || over) print_status_table(now_ns);
        break;
      case Command::kList:
        if (over) {
          const DiscoverySnapshot s = discovery_.snapshot();
          std::fputs((json_ ? list_json(s, own_prefix_) + "\n" : list_text(s, own_prefix_)).c_str(),
                     stdout);
          std::fflush(stdout);
          finish();
          return;
        }
        break;
      case Command::kEcho:
        for (Arrival& a : taps_[0]->drain()) {
          if (count_ != 0 && echoed_ >= count_) break;
          std::fputs(a.text.c_str(), stdout);
          std::fputs(json_ ? "\n" : "---\n", stdout);
          ++echoed_;
        }
        std::fflush(stdout);
        if (count_ != 0 && echoed_ >= count_) {
          finish();
          return;
        }
        break;
      case Command::kHz:
        for (const Arrival& a : taps_[0]->drain()) {
          arrivals_.push_back(a.received_ns);
          if (arrivals_.size() > window_) arrivals_.pop_front();
        }
        if (now_ns >= next_report_ns_) print_rate(now_ns);
        break;
      case Command::kLatency:
        if (latency_.size() != taps_.size()) latency_.resize(taps_.size());
        for (std::size_t i = 0; i < taps_.size(); ++i) {
          for (const Arrival& a : taps_[i]->drain()) {
            const std::int64_t d = a.received_ns - a.source_stamp_ns;
            // CLOCK_MONOTONIC is per host: a stamp from another host's clock gives nonsense.
            if (d < 0 || d > 10 * kSecondNs) {
              ++foreign_stamps_;
            } else {
              latency_[i].push_back(static_cast<double>(d) / 1e3);
            }
          }
        }
        if (now_ns >= next_report_ns_) print_latency();
        break;
    }
    if (now_ns >= next_report_ns_)
      next_report_ns_ +=
          kSecondNs * std::max<std::int64_t>(1, (now_ns - next_report_ns_) / kSecondNs + 1);
    if (over) finish();
  }

  // ---- no command: one line per ServiceStatus, as since the first version ----
  void print_status_line(const exo::ServiceStatus& s) {
    if (!only_.empty() && s.service() != only_) return;
    const auto& l = s.loop();
    if (json_) {
      // Flat, as since the first version: deploy/demo.sh and scripts/soak.sh read these keys.
      std::printf(
          "{\"service\":\"%s\",\"instance\":\"%s\",\"stamp_ns\":%lld,\"state\":\"%s\","
          "\"cycles\":%llu,\"overruns\":%llu,"
          "\"latency_p50_us\":%.1f,\"latency_p99_us\":%.1f,\"latency_max_us\":%.1f,"
          "\"deadline_misses\":%llu,\"seq_gaps\":%llu,\"rejected\":%llu,\"liveliness_changes\":%"
          "llu",
          s.service().c_str(), s.instance().c_str(), static_cast<long long>(s.stamp_ns()),
          to_string(s.state()), static_cast<unsigned long long>(l.cycles()),
          static_cast<unsigned long long>(l.overruns()), l.latency_p50_us(), l.latency_p99_us(),
          l.latency_max_us(), static_cast<unsigned long long>(s.deadline_misses()),
          static_cast<unsigned long long>(s.seq_gaps()),
          static_cast<unsigned long long>(s.rejected_samples()),
          static_cast<unsigned long long>(s.liveliness_changes()));
      std::printf(",\"counters\":{");
      for (std::size_t i = 0; i < s.counters().size(); ++i) {
        std::printf("%s\"%s\":%llu", i == 0 ? "" : ",", s.counters()[i].name().c_str(),
                    static_cast<unsigned long long>(s.counters()[i].value()));
      }
      std::printf("},\"message\":\"");
      for (const char* c = s.message().c_str(); *c != '\0'; ++c) {
        if (*c == '"' || *c == '\\') std::putchar('\\');
        if (static_cast<unsigned char>(*c) >= 0x20) std::putchar(*c);
      }
      std::printf("\"}\n");
      std::fflush(stdout);  // a reader (deploy/demo.sh) follows the file line by line
      return;
    }
    std::printf(
        "%-16s %-10s cycles=%-9llu p50=%.0fus p99=%.0fus max=%.0fus dl_miss=%llu gaps=%llu "
        "rej=%llu  %s\n",
        s.service().c_str(), to_string(s.state()), static_cast<unsigned long long>(l.cycles()),
        l.latency_p50_us(), l.latency_p99_us(), l.latency_max_us(),
        static_cast<unsigned long long>(s.deadline_misses()),
        static_cast<unsigned long long>(s.seq_gaps()),
        static_cast<unsigned long long>(s.rejected_samples()), s.message().c_str());
    if (counters_) {
      std::printf("                ");
      for (const auto& c : s.counters()) {
        std::printf(" %s=%llu", c.name().c_str(), static_cast<unsigned long long>(c.value()));
      }
      std::printf("\n");
    }
  }

  // ---- status: the newest ServiceStatus of every service as a table ----
  struct Row {
    exo::ServiceStatus last;
    std::int64_t received_ns = 0;
    double rate_hz = NAN;  // loop cycles per second between its last two samples
  };

  void keep_status(const exo::ServiceStatus& s, std::int64_t now_ns) {
    if (!only_.empty() && s.service() != only_) return;
    const std::string key = std::string(s.service().c_str()) + "/" + s.instance().c_str();
    Row& r = rows_[key];
    if (r.received_ns != 0 && s.stamp_ns() > r.last.stamp_ns() &&
        s.loop().cycles() >= r.last.loop().cycles()) {
      r.rate_hz = static_cast<double>(s.loop().cycles() - r.last.loop().cycles()) * 1e9 /
                  static_cast<double>(s.stamp_ns() - r.last.stamp_ns());
    }
    r.last = s;
    r.received_ns = now_ns;
  }

  void print_status_table(std::int64_t now_ns) {
    std::string out;
    char line[640];
    if (json_) {
      out = "{\"services\":[";
      bool first = true;
      for (const auto& [key, r] : rows_) {
        std::snprintf(line, sizeof line,
                      "%s{\"age_s\":%.1f,\"rate_hz\":%s,\"status\":", first ? "" : ",",
                      static_cast<double>(now_ns - r.received_ns) / 1e9,
                      std::isfinite(r.rate_hz) ? std::to_string(r.rate_hz).c_str() : "null");
        out += line + to_json(r.last) + "}";
        first = false;
      }
      out += "]}\n";
    } else {
      if (tty_) out += "\033[H\033[2J";  // redraw in place on a terminal
      std::snprintf(line, sizeof line, "%-16s %-10s %9s %8s %8s %9s %8s %6s %6s  %s\n", "SERVICE",
                    "STATE", "RATE_HZ", "P50_US", "P99_US", "MAX_US", "DL_MISS", "GAPS", "REJ",
                    "MESSAGE");
      out += line;
      for (const auto& [key, r] : rows_) {
        const auto& l = r.last.loop();
        const double age_s = static_cast<double>(now_ns - r.received_ns) / 1e9;
        std::string message = r.last.message().c_str();
        // A service that stopped reporting is not "active": say how long it has been silent.
        if (age_s > 3.0)
          message = "(no status for " + std::to_string(static_cast<int>(age_s)) + " s) " + message;
        char rate[16] = "-";  // until two samples give it
        if (std::isfinite(r.rate_hz)) std::snprintf(rate, sizeof rate, "%.1f", r.rate_hz);
        std::snprintf(line, sizeof line,
                      "%-16s %-10s %9s %8.0f %8.0f %9.0f %8llu %6llu %6llu  %s\n",
                      r.last.service().c_str(), state_cell(r.last).c_str(), rate,
                      l.latency_p50_us(), l.latency_p99_us(), l.latency_max_us(),
                      static_cast<unsigned long long>(r.last.deadline_misses()),
                      static_cast<unsigned long long>(r.last.seq_gaps()),
                      static_cast<unsigned long long>(r.last.rejected_samples()), message.c_str());
        out += line;
      }
      if (rows_.empty()) out += "(no ServiceStatus received yet)\n";
      if (!tty_) out += "\n";
    }
    std::fputs(out.c_str(), stdout);
    std::fflush(stdout);
  }

  // ---- hz: arrival rate of one topic over the last `window` samples ----
  void print_rate(std::int64_t now_ns) {
    const double elapsed_s = static_cast<double>(now_ns - start_ns_) / 1e9;
    if (arrivals_.size() < 2) {
      if (json_) {
        std::printf("{\"topic\":\"%s\",\"samples\":%zu,\"rate_hz\":null}\n", topic_->name,
                    arrivals_.size());
      } else {
        std::printf("%s: no samples yet (%.0f s)\n", topic_->name, elapsed_s);
      }
      return;
    }
    std::vector<double> periods_ms;
    periods_ms.reserve(arrivals_.size() - 1);
    for (std::size_t i = 1; i < arrivals_.size(); ++i)
      periods_ms.push_back(static_cast<double>(arrivals_[i] - arrivals_[i - 1]) / 1e6);
    double mean = 0;
    for (const double p : periods_ms) mean += p;
    mean /= static_cast<double>(periods_ms.size());
    double var = 0;
    for (const double p : periods_ms) var += (p - mean) * (p - mean);
    const double sd = std::sqrt(var / static_cast<double>(periods_ms.size()));
    const auto [mn, mx] = std::minmax_element(periods_ms.begin(), periods_ms.end());
    const double rate = mean > 0 ? 1e3 / mean : NAN;
    // The newest sample's age: a topic that stopped shows it here at once.
    const double silent_s = static_cast<double>(now_ns - arrivals_.back()) / 1e9;
    const dds::ReaderCounters& c = taps_[0]->counters();
    if (json_) {
      std::printf(
          "{\"topic\":\"%s\",\"rate_hz\":%.3f,\"period_mean_ms\":%.4f,\"period_min_ms\":%.4f,"
          "\"period_max_ms\":%.4f,\"period_sd_ms\":%.4f,\"window\":%zu,\"silent_s\":%.3f,"
          "\"received\":%llu,\"seq_gaps\":%llu}\n",
          topic_->name, rate, mean, *mn, *mx, sd, periods_ms.size() + 1, silent_s,
          static_cast<unsigned long long>(c.received.load()),
          static_cast<unsigned long long>(c.seq_gaps.load()));
    } else {
      std::printf(
          "%s: average rate %.2f Hz  min %.3f ms  max %.3f ms  std dev %.3f ms  window %zu%s  "
          "(seq gaps %llu)\n",
          topic_->name, rate, *mn, *mx, sd, periods_ms.size() + 1,
          silent_s > 1.0 ? ("  SILENT " + std::to_string(static_cast<int>(silent_s)) + " s").c_str()
                         : "",
          static_cast<unsigned long long>(c.seq_gaps.load()));
    }
  }

  // ---- latency: now - source_stamp_ns per stamped topic, over the last second ----
  void print_latency() {
    std::string out = json_ ? "{\"topics\":[" : "";
    char line[320];
    for (std::size_t i = 0; i < taps_.size(); ++i) {
      std::vector<double>& v = latency_[i];
      const double p50 = percentile(v, 0.5), p99 = percentile(v, 0.99);
      const double mx = v.empty() ? NAN : *std::max_element(v.begin(), v.end());
      if (json_) {
        auto num = [](double x) {
          return std::isfinite(x) ? std::to_string(x) : std::string("null");
        };
        std::snprintf(line, sizeof line,
                      "%s{\"topic\":\"%s\",\"samples\":%zu,\"p50_us\":%s,\"p99_us\":%s,"
                      "\"max_us\":%s}",
                      i == 0 ? "" : ",", tap_topics_[i]->name, v.size(), num(p50).c_str(),
                      num(p99).c_str(), num(mx).c_str());
      } else {
        std::snprintf(line, sizeof line,
                      "%-24s %6zu samples  p50 %8.0f us  p99 %8.0f us  max %8.0f us\n",
                      tap_topics_[i]->name, v.size(), p50, p99, mx);
      }
      out += line;
      v.clear();
    }
    if (json_) {
      out += "],\"foreign_stamps\":" + std::to_string(foreign_stamps_) + "}\n";
    } else {
      if (foreign_stamps_ > 0)
        out += "  " + std::to_string(foreign_stamps_) +
               " samples with a stamp from another clock (another host?) were left out\n";
      out += "\n";
    }
    std::fputs(out.c_str(), stdout);
    std::fflush(stdout);
  }

  Command command_;
  std::string topic_name_;
  const TopicInfo* topic_ = nullptr;
  bool json_ = false;
  bool counters_ = false;
  bool tty_ = false;
  std::string only_;
  double duration_s_ = 0;
  std::uint64_t count_ = 0;
  std::size_t window_ = 1000;
  int exit_code_ = kKeepRunning;

  DiscoveryLog discovery_;  // before the participant exists; outlives it
  std::string own_prefix_;
  std::int64_t start_ns_ = 0;
  std::int64_t next_report_ns_ = 0;

  std::unique_ptr<dds::Reader<exo::ServiceStatusPubSubType>> status_;
  exo::ServiceStatus sample_;
  std::map<std::string, Row> rows_;

  std::vector<std::unique_ptr<Tap>> taps_;
  std::vector<const TopicInfo*> tap_topics_;
  std::uint64_t echoed_ = 0;
  std::deque<std::int64_t> arrivals_;
  std::vector<std::vector<double>> latency_;
  std::uint64_t foreign_stamps_ = 0;
};

}  // namespace
}  // namespace exo::monitor

int main(int argc, char** argv) {
  using exo::monitor::Command;
  // COMMAND [TOPIC] come first, as with `ros2 topic`; the options follow.
  Command command = Command::kStream;
  std::string topic;
  int first_option = 1;
  if (argc > 1 && argv[1][0] != '-') {
    const std::string c = argv[1];
    first_option = 2;
    if (c == "status") {
      command = Command::kStatus;
    } else if (c == "list") {
      command = Command::kList;
    } else if (c == "echo" || c == "hz") {
      command = c == "echo" ? Command::kEcho : Command::kHz;
      if (argc < 3 || argv[2][0] == '-') {
        std::fprintf(stderr, "exo_monitor: %s needs a TOPIC (exo_monitor list shows them)\n",
                     c.c_str());
        return exo::service::kExitBadConfig;
      }
      topic = argv[2];
      first_option = 3;
    } else if (c == "latency") {
      command = Command::kLatency;
    } else {
      std::fprintf(stderr,
                   "exo_monitor: unknown command '%s' (status, list, echo TOPIC, hz TOPIC, "
                   "latency; none: every ServiceStatus as it arrives)\n",
                   c.c_str());
      return exo::service::kExitBadConfig;
    }
  }
  std::vector<char*> args = {argv[0]};
  for (int i = first_option; i < argc; ++i) args.push_back(argv[i]);

  exo::service::ServiceInfo info;
  info.name = "exo_monitor";
  info.summary =
      "Watches the system over DDS; runs on any host of the domain (same dds: section as the\n"
      "services there). Usage: exo_monitor [COMMAND [TOPIC]] [options]\n"
      "  (no command)   every ServiceStatus as it arrives, one line (or --json object) each\n"
      "  status         a table of every service's newest ServiceStatus, redrawn every second:\n"
      "                 state, loop rate, latency p50/p99/max, deadline misses, seq gaps,\n"
      "                 rejected inputs, message (--json: one object per second)\n"
      "  list           after --duration (3 s) of discovery: the participants (name, GUID\n"
      "                 prefix, locators) and every topic with its type, writers and readers\n"
      "  echo TOPIC     every sample of TOPIC as text (arrays cut at 16 values) or --json\n"
      "  hz TOPIC       every second: arrival rate, period min/max/std dev over --window\n"
      "                 samples (1000), seq gaps; SILENT when the topic stopped\n"
      "  latency        every second, per stamped topic (SensorFrame ... JointCommand): arrival\n"
      "                 time here minus the sample's source_stamp_ns (the SYNC of its cycle),\n"
      "                 p50/p99/max. CLOCK_MONOTONIC is per host: only meaningful on the\n"
      "                 host of exo_can_io; stamps from another clock are counted and left out\n"
      "TOPIC: exo/SensorFrame or SensorFrame (also GaitPhase, IntentEstimate, DesiredTrajectory,\n"
      "JointCommand, Policy, IntentModel, CycleRecord, ServiceStatus). A reader on a 1 kHz topic\n"
      "costs its writer one more delivery per sample (docs/monitoring.md).";
  info.config_help = "  monitor: {json: false, counters: false}\n";
  info.options = {{"json", "", "JSON output (one object per line)"},
                  {"counters", "", "no command: also print each service's named counters"},
                  {"service", "NAME", "no command, status: only this service"},
                  {"duration", "S", "stop after S seconds with exit 0 (list: 3; others: 0 = run)"},
                  {"count", "N", "echo: stop after N samples with exit 0 (0: no limit)"},
                  {"window", "N", "hz: samples the statistics are taken over (1000)"}};
  exo::monitor::MonitorService service(command, topic);
  return exo::service::run_service(static_cast<int>(args.size()), args.data(), info, service);
}
