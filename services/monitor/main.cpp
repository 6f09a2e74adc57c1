/// exo_monitor: prints every ServiceStatus on the domain, one line per sample (or JSON lines),
/// so a person (or a test) can watch the system without other tools.

#include <cstdio>
#include <map>
#include <mutex>

#include "dds/endpoints.hpp"
#include "exo_types/service_statusPubSubTypes.h"
#include "service/runner.hpp"

namespace exo::monitor {
namespace {

const char* state_name(exo::ServiceState s) {
  switch (s) {
    case exo::STATE_INIT:
      return "init";
    case exo::STATE_CONFIGURED:
      return "configured";
    case exo::STATE_ACTIVE:
      return "active";
    case exo::STATE_DEGRADED:
      return "degraded";
    case exo::STATE_SAFE:
      return "safe";
    case exo::STATE_FAULT:
      return "fault";
    case exo::STATE_STOPPING:
      return "stopping";
  }
  return "?";
}

class MonitorService final : public service::Service {
 public:
  void load_config(const config::Node& root,
                   const std::map<std::string, std::string>& options) override {
    if (auto n = root.child_if("monitor")) {
      json_ = n->get_or("json", json_);
      counters_ = n->get_or("counters", counters_);
    }
    if (options.count("json") != 0) json_ = true;
    if (options.count("counters") != 0) counters_ = true;
    if (auto it = options.find("service"); it != options.end()) only_ = it->second;
  }
  void configure(service::Context& ctx) override {
    reader_ = std::make_unique<dds::Reader<exo::ServiceStatusPubSubType>>(
        *ctx.participant, dds::topics::kServiceStatus, dds::TopicClass::kStatus, ctx.wakeup);
    std::setvbuf(stdout, nullptr, _IOLBF, 0);
  }
  service::LoopSpec loop_spec() const override {
    service::LoopSpec s;
    s.kind = service::LoopSpec::Kind::kEvent;
    s.timeout_ns = 200'000'000;
    return s;
  }
  std::int64_t update(std::int64_t) noexcept override {
    // Not a real-time service: printing here is fine.
    while (reader_->take(sample_)) print(sample_);
    return -1;
  }

 private:
  void print(const exo::ServiceStatus& s) noexcept {
    if (!only_.empty() && s.service() != only_) return;
    const auto& l = s.loop();
    if (json_) {
      std::printf(
          "{\"service\":\"%s\",\"instance\":\"%s\",\"stamp_ns\":%lld,\"state\":\"%s\","
          "\"cycles\":%llu,\"overruns\":%llu,"
          "\"latency_p50_us\":%.1f,\"latency_p99_us\":%.1f,\"latency_max_us\":%.1f,"
          "\"deadline_misses\":%llu,\"seq_gaps\":%llu,\"rejected\":%llu,\"liveliness_changes\":%"
          "llu",
          s.service().c_str(), s.instance().c_str(), static_cast<long long>(s.stamp_ns()),
          state_name(s.state()), static_cast<unsigned long long>(l.cycles()),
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
        s.service().c_str(), state_name(s.state()), static_cast<unsigned long long>(l.cycles()),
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

  std::unique_ptr<dds::Reader<exo::ServiceStatusPubSubType>> reader_;
  exo::ServiceStatus sample_;
  bool json_ = false;
  bool counters_ = false;
  std::string only_;
};

}  // namespace
}  // namespace exo::monitor

int main(int argc, char** argv) {
  exo::service::ServiceInfo info;
  info.name = "exo_monitor";
  info.summary =
      "Prints every exo/ServiceStatus on the DDS domain: one line per service and second\n"
      "(state, loop latency, deadline misses, gaps, rejected inputs, message).";
  info.config_help = "  monitor: {json: false, counters: false}\n";
  info.options = {{"json", "", "one JSON object per line"},
                  {"counters", "", "also print each service's named counters"},
                  {"service", "NAME", "only this service"}};
  exo::monitor::MonitorService service;
  return exo::service::run_service(argc, argv, info, service);
}
