/// exo_replay: publishes the samples of an exo recording again, at the recorded pace (or
/// --rate times it, 0: as fast as it can), with their recorded contents (seq and stamps
/// included). Replay into a domain without the services that write those topics: two writers of
/// one topic make nonsense for every reader.

#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "command_line.hpp"
#include "dds/endpoints.hpp"
#include "payload.hpp"
#include "recording.hpp"
#include "rt/clock.hpp"
#include "service/runner.hpp"
#include "topic_list.hpp"
#include "topic_types.hpp"

namespace exo::record {
namespace {

class AnyPublisher {
 public:
  virtual ~AnyPublisher() = default;
  /// False when the bytes do not decode as the type or the write fails.
  virtual bool publish(Record& r) = 0;
};

template <typename PubSub>
class TopicPublisher final : public AnyPublisher {
 public:
  TopicPublisher(dds::Participant& p, const monitor::TopicInfo& topic)
      : writer_(p, topic.name, topic.cls) {}
  bool publish(Record& r) override {
    return record::decode_payload(type_, r.payload, sample_) && writer_.write(sample_);
  }

 private:
  PubSub type_;
  typename PubSub::type sample_;
  dds::Writer<PubSub> writer_;
};

class ReplayService final : public service::Service {
 public:
  void load_config(const config::Node& root,
                   const std::map<std::string, std::string>& options) override {
    const std::string file = "<command line>";
    std::string in_file = file, in_key = "--in";
    if (auto n = root.child_if("replay")) {
      if (n->has("in")) {
        in_ = n->get<std::string>("in");
        in_file = n->file();
        in_key = "replay.in";
      }
      rate_ = n->get_or_in("rate", rate_, 0.0, 1000.0);
      delay_s_ = n->get_or_in("delay_s", delay_s_, 0.0, 600.0);
    }
    if (auto it = options.find("in"); it != options.end()) {
      in_ = it->second;
      in_file = file;
      in_key = "--in";
    }
    if (in_.empty()) {
      if (const std::string other = root.first_unread_key(); !other.empty())
        root.fail(other, "unknown key (and the recording, --in, is missing)");
      throw config::ConfigError(file, "--in", "the recording to replay is required");
    }
    rate_ =
        monitor::number_option(options, "rate", rate_, 0.0, 1000.0, false, "a number in [0, 1000]");
    delay_s_ = monitor::number_option(options, "delay", delay_s_, 0.0, 600.0, false,
                                      "a number in [0, 600]");
    try {
      reader_ = std::make_unique<RecordingReader>(RecordingReader::open(in_));
    } catch (const std::runtime_error& e) {
      throw config::ConfigError(in_file, in_key, e.what());
    }
    // Every topic of the file by default, but JointCommand: replayed commands are a motor's
    // torque; they are only sent when asked for by name.
    std::vector<std::string> names;
    for (const RecordedTopic& t : reader_->topics()) {
      if (t.name != dds::topics::kJointCommand) names.push_back(t.name);
    }
    if (auto it = options.find("topics"); it != options.end()) names = split_list(it->second);
    for (const monitor::TopicInfo* t : parse_topics(names, file, "--topics"))
      selected_.insert(t->name);
  }

  void configure(service::Context& ctx) override {
    logger_ = ctx.logger;
    const std::vector<RecordedTopic>& topics = reader_->topics();
    publishers_.resize(topics.size());
    counts_.assign(topics.size(), 0);
    for (std::size_t i = 0; i < topics.size(); ++i) {
      const monitor::TopicInfo* t = monitor::find_topic(topics[i].name);
      if (t == nullptr || selected_.count(t->name) == 0) continue;
      if (topics[i].type != t->type) {
        logger_->warn("event=topic_skipped topic={} type={} expected={}", topics[i].name,
                      topics[i].type, t->type);
        continue;
      }
      (void)monitor::visit_type(*t, [&]<typename PubSub>(std::type_identity<PubSub>) {
        publishers_[i] = std::make_unique<TopicPublisher<PubSub>>(*ctx.participant, *t);
      });
    }
    start_ns_ = rt::now_ns() + static_cast<std::int64_t>(delay_s_ * 1e9);
    logger_->info("event=replaying file={} rate={} delay_s={}", in_, rate_, delay_s_);
  }

  service::LoopSpec loop_spec() const override {
    service::LoopSpec s;
    s.kind = service::LoopSpec::Kind::kEvent;
    s.timeout_ns = 500'000;  // the pace is kept to about half a millisecond
    return s;
  }

  // Not a real-time service: reads the file on the runner's event loop.
  std::int64_t update(std::int64_t now_ns) noexcept override {
    if (exit_ != kKeepRunning || now_ns < start_ns_) return -1;
    try {
      // As fast as it can still yields now and then, so a stop signal is heard.
      for (int n = 0; n < 2000; ++n) {
        if (!pending_) pending_ = reader_->next();
        if (!pending_) {
          finish();
          return -1;
        }
        if (first_ns_ < 0) first_ns_ = pending_->received_ns;
        if (rate_ > 0) {
          const auto due =
              start_ns_ + static_cast<std::int64_t>(
                              static_cast<double>(pending_->received_ns - first_ns_) / rate_);
          if (due > now_ns) return -1;
        }
        AnyPublisher* p = publishers_[pending_->topic].get();
        if (p != nullptr) {
          if (p->publish(*pending_)) {
            ++counts_[pending_->topic];
          } else {
            ++failed_;
          }
        }
        pending_.reset();
      }
    } catch (const std::exception& e) {
      logger_->error("event=replay_failed error={}", e.what());
      exit_ = service::kExitFailure;
    }
    return -1;
  }

  int exit_request() const noexcept override { return exit_; }

  void shutdown() noexcept override { publishers_.clear(); }

 private:
  void finish() {
    std::string counts;
    std::uint64_t total = 0;
    const std::vector<RecordedTopic>& topics = reader_->topics();
    for (std::size_t i = 0; i < topics.size(); ++i) {
      if (!publishers_[i]) continue;
      counts += std::string(counts.empty() ? "" : ",") + "\"" + topics[i].name +
                "\":" + std::to_string(counts_[i]);
      total += counts_[i];
    }
    const double took_s = static_cast<double>(rt::now_ns() - start_ns_) / 1e9;
    std::printf(
        "{\"file\":\"%s\",\"published\":%llu,\"failed\":%llu,\"took_s\":%.3f,\"damaged\":\"%s\","
        "\"topics\":{%s}}\n",
        in_.c_str(), static_cast<unsigned long long>(total),
        static_cast<unsigned long long>(failed_), took_s, reader_->damaged().c_str(),
        counts.c_str());
    std::fflush(stdout);
    if (!reader_->damaged().empty())
      logger_->warn("event=recording_damaged file={} what=\"{}\"", in_, reader_->damaged());
    logger_->info("event=replayed file={} published={} failed={} took_s={:.3f}", in_, total,
                  failed_, took_s);
    exit_ = failed_ == 0 ? service::kExitOk : service::kExitFailure;
  }

  std::string in_;
  double rate_ = 1.0;
  double delay_s_ = 1.0;
  std::set<std::string> selected_;
  std::unique_ptr<RecordingReader> reader_;
  std::shared_ptr<spdlog::logger> logger_;
  std::vector<std::unique_ptr<AnyPublisher>> publishers_;
  std::vector<std::uint64_t> counts_;
  std::optional<Record> pending_;
  std::int64_t start_ns_ = 0;
  std::int64_t first_ns_ = -1;
  std::uint64_t failed_ = 0;
  int exit_ = kKeepRunning;
};

}  // namespace
}  // namespace exo::record

int main(int argc, char** argv) {
  exo::service::ServiceInfo info;
  info.name = "exo_replay";
  info.summary =
      "Publishes an exo recording (exo_record) again with its recorded contents, at the\n"
      "recorded pace times --rate (0: as fast as it can; best-effort topics may then lose\n"
      "samples at slow readers), after --delay seconds of discovery. exo/JointCommand is only\n"
      "replayed when --topics names it. Replay into a domain where no service writes those\n"
      "topics. Prints a JSON summary (samples published per topic) at the end and exits 0.";
  info.config_help = "  replay: {in: FILE, rate: 1.0, delay_s: 1.0}\n";
  info.options = {{"in", "FILE", "the recording"},
                  {"rate", "R", "pace: R times the recorded one (1; 0: as fast as it can)"},
                  {"delay", "S", "wait S seconds for the readers before the first sample (1)"},
                  {"topics", "LIST", "only these topics (every one in the file but JointCommand)"}};
  exo::record::ReplayService service;
  return exo::service::run_service(argc, argv, info, service);
}
