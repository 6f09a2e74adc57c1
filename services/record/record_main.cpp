/// exo_record: records chosen topics of the running system to an exo recording
/// (recording.hpp, docs/recording.md), each sample with its arrival time. It is one more reader
/// on each topic: the writers do not wait for it.

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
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

// Records arrive on Fast DDS's listener threads, one per reader; the loop writes them.
class Inbox {
 public:
  void push(Record&& r) {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (queue_.size() >= kMaxQueued) {
      ++dropped_;
      return;
    }
    queue_.push_back(std::move(r));
  }
  std::vector<Record> take() {
    std::vector<Record> out;
    const std::lock_guard<std::mutex> lock(mutex_);
    out.swap(queue_);
    return out;
  }
  std::uint64_t dropped() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return dropped_;
  }

 private:
  static constexpr std::size_t kMaxQueued = 1'000'000;  // ~20 s of everything unwritten
  mutable std::mutex mutex_;
  std::vector<Record> queue_;
  std::uint64_t dropped_ = 0;
};

class AnyRecorder {
 public:
  virtual ~AnyRecorder() = default;
};

// One topic: every sample serialized again into the bytes DDS delivered (same type, same
// encoding) and queued with its arrival time.
template <typename PubSub>
class TopicRecorder final : public AnyRecorder, private dds::ReaderSink<typename PubSub::type> {
 public:
  using Sample = typename PubSub::type;
  TopicRecorder(dds::Participant& p, const monitor::TopicInfo& topic, std::uint32_t index,
                Inbox& inbox, dds::Wakeup* wakeup)
      : index_(index),
        inbox_(inbox),
        wakeup_(wakeup),
        reader_(p, topic.name, topic.cls, nullptr, this) {}

 private:
  void on_sample(const Sample& sample, const dds::TakeInfo& info) noexcept override {
    try {
      Record r;
      if (!record::encode_payload(type_, sample, r.payload)) return;
      r.topic = index_;
      r.received_ns = info.received_ns;
      r.source_timestamp_ns = info.source_timestamp_ns;
      inbox_.push(std::move(r));
    } catch (const std::bad_alloc&) {
      return;
    }
    if (wakeup_ != nullptr) wakeup_->signal();
  }

  PubSub type_;
  std::uint32_t index_;
  Inbox& inbox_;
  dds::Wakeup* wakeup_;
  dds::Reader<PubSub> reader_;  // last: its listener uses the members above
};

class RecordService final : public service::Service {
 public:
  void load_config(const config::Node& root,
                   const std::map<std::string, std::string>& options) override {
    const std::string cli = "<command line>";
    std::vector<std::string> names;
    for (const monitor::TopicInfo& t : monitor::known_topics()) names.push_back(t.name);
    std::string names_file = cli, names_key = "--topics", out_file = cli, out_key = "--out";
    if (auto n = root.child_if("record")) {
      if (n->has("out")) {
        out_ = n->get<std::string>("out");
        out_file = n->file();
        out_key = "record.out";
      }
      if (n->has("topics")) {
        names = n->get_list<std::string>("topics", 1);
        names_file = n->file();
        names_key = "record.topics";
      }
    }
    if (auto it = options.find("out"); it != options.end()) {
      out_ = it->second;
      out_file = cli;
      out_key = "--out";
    }
    if (auto it = options.find("topics"); it != options.end()) {
      names = split_list(it->second);
      names_file = cli;
      names_key = "--topics";
    }
    topics_ = parse_topics(names, names_file, names_key);
    if (out_.empty()) {
      if (const std::string other = root.first_unread_key(); !other.empty())
        root.fail(other, "unknown key (and the recording's file, --out, is missing)");
      throw config::ConfigError(cli, "--out", "the recording's file is required");
    }
    const std::filesystem::path dir = std::filesystem::absolute(out_).parent_path();
    if (access(dir.c_str(), W_OK) != 0) {
      throw config::ConfigError(out_file, out_key,
                                "'" + out_ + "': directory " + dir.string() + " is not writable");
    }
    duration_s_ = monitor::number_option(options, "duration", duration_s_, 0.0,
                                         std::numeric_limits<double>::max(), false,
                                         "a number of seconds >= 0");
  }

  void configure(service::Context& ctx) override {
    logger_ = ctx.logger;
    std::vector<RecordedTopic> header;
    for (const monitor::TopicInfo* t : topics_) header.push_back({t->name, t->type});
    writer_ = std::make_unique<RecordingWriter>(RecordingWriter::create(out_, header));
    counts_.assign(topics_.size(), 0);
    for (std::uint32_t i = 0; i < topics_.size(); ++i) {
      (void)monitor::visit_type(*topics_[i], [&]<typename PubSub>(std::type_identity<PubSub>) {
        recorders_.push_back(std::make_unique<TopicRecorder<PubSub>>(*ctx.participant, *topics_[i],
                                                                     i, inbox_, ctx.wakeup));
      });
    }
    start_ns_ = rt::now_ns();
    last_flush_ns_ = start_ns_;
    logger_->info("event=recording file={} topics={}", out_, topics_.size());
  }

  service::LoopSpec loop_spec() const override {
    service::LoopSpec s;
    s.kind = service::LoopSpec::Kind::kEvent;
    s.timeout_ns = 100'000'000;
    return s;
  }

  // Not a real-time service: writes the file on the runner's event loop.
  std::int64_t update(std::int64_t now_ns) noexcept override {
    write_waiting();
    if (now_ns - last_flush_ns_ > 1'000'000'000) {
      if (!writer_->flush()) fail("flush");
      last_flush_ns_ = now_ns;
    }
    if (duration_s_ > 0 && now_ns - start_ns_ >= static_cast<std::int64_t>(duration_s_ * 1e9) &&
        exit_ == kKeepRunning) {
      exit_ = service::kExitOk;
    }
    return -1;
  }

  int exit_request() const noexcept override { return exit_; }

  void shutdown() noexcept override {
    recorders_.clear();  // no sample after this
    if (!writer_) return;
    write_waiting();
    if (!writer_->flush()) fail("flush");
    std::string counts;
    for (std::size_t i = 0; i < topics_.size(); ++i) {
      counts += std::string(i == 0 ? "" : ",") + "\"" + topics_[i]->name +
                "\":" + std::to_string(counts_[i]);
    }
    // The summary a script reads (stdout); the log has the same.
    std::printf("{\"file\":\"%s\",\"records\":%llu,\"dropped\":%llu,\"topics\":{%s}}\n",
                out_.c_str(), static_cast<unsigned long long>(writer_->records()),
                static_cast<unsigned long long>(inbox_.dropped()), counts.c_str());
    std::fflush(stdout);
    logger_->info("event=recorded file={} records={} dropped={}", out_, writer_->records(),
                  inbox_.dropped());
    writer_.reset();
  }

 private:
  void write_waiting() noexcept {
    try {
      for (const Record& r : inbox_.take()) {
        if (!writer_->append(r)) {
          fail("write");
          return;
        }
        ++counts_[r.topic];
      }
    } catch (const std::exception&) {
      fail("queue");
    }
  }
  void fail(const char* what) noexcept {
    if (exit_ == service::kExitFailure) return;
    logger_->error("event=recording_failed step={} file={} errno={}", what, out_,
                   std::strerror(errno));
    exit_ = service::kExitFailure;  // a recording that loses samples must not look complete
  }

  std::string out_;
  std::vector<const monitor::TopicInfo*> topics_;
  double duration_s_ = 0;
  std::shared_ptr<spdlog::logger> logger_;
  std::unique_ptr<RecordingWriter> writer_;
  Inbox inbox_;
  std::vector<std::unique_ptr<AnyRecorder>> recorders_;
  std::vector<std::uint64_t> counts_;
  std::int64_t start_ns_ = 0;
  std::int64_t last_flush_ns_ = 0;
  int exit_ = kKeepRunning;
};

}  // namespace
}  // namespace exo::record

int main(int argc, char** argv) {
  exo::service::ServiceInfo info;
  info.name = "exo_record";
  info.summary =
      "Records topics of the running system to a file (docs/recording.md), each sample with\n"
      "its arrival time and its bytes as DDS delivered them. One more reader per topic: the\n"
      "writers do not wait for it. Prints a JSON summary (records per topic) when it stops.";
  info.config_help =
      "  record: {out: FILE, topics: [exo/SensorFrame, ...] (all nine)}\n"
      "  (--out and --topics override them)\n";
  info.options = {{"out", "FILE", "the recording to write (replaced if it exists)"},
                  {"topics", "LIST", "comma-separated topics, full or short names (all)"},
                  {"duration", "S", "stop after S seconds with exit 0 (0: until SIGINT)"}};
  exo::record::RecordService service;
  return exo::service::run_service(argc, argv, info, service);
}
