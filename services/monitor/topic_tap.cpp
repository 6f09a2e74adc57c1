#include "topic_tap.hpp"

#include <atomic>

#include "sample_text.hpp"
#include "topic_types.hpp"

namespace exo::monitor {
namespace {

template <typename T>
concept HasSourceStamp = requires(const T& t) {
  t.source_stamp_ns();
};

template <typename PubSub>
class TopicTap final : public Tap, private dds::ReaderSink<typename PubSub::type> {
 public:
  using Sample = typename PubSub::type;

  TopicTap(dds::Participant& participant, const TopicInfo& topic, TapFormat format,
           dds::Wakeup* wakeup)
      : format_(format),
        wakeup_(wakeup),
        reader_(participant, topic.name, topic.cls, nullptr, this) {}

  std::vector<Arrival> drain() override {
    std::vector<Arrival> out;
    const std::lock_guard<std::mutex> lock(mutex_);
    out.swap(queue_);
    return out;
  }
  std::uint64_t dropped() const override { return dropped_.load(); }
  const dds::ReaderCounters& counters() const override { return reader_.counters(); }

 private:
  void on_sample(const Sample& sample, const dds::TakeInfo& info) noexcept override {
    Arrival a;
    a.received_ns = info.received_ns;
    if constexpr (HasSourceStamp<Sample>) a.source_stamp_ns = sample.source_stamp_ns();
    try {
      if (format_ == TapFormat::kJson) a.text = to_json(sample);
      if (format_ == TapFormat::kText) a.text = to_text(sample);
      const std::lock_guard<std::mutex> lock(mutex_);
      if (queue_.size() >= kMaxQueued) {
        dropped_.fetch_add(1);
      } else {
        queue_.push_back(std::move(a));
      }
    } catch (const std::bad_alloc&) {
      dropped_.fetch_add(1);
    }
    if (wakeup_ != nullptr) wakeup_->signal();
  }

  TapFormat format_;
  dds::Wakeup* wakeup_;
  std::mutex mutex_;
  std::vector<Arrival> queue_;
  std::atomic<std::uint64_t> dropped_{0};
  dds::Reader<PubSub> reader_;  // last: its listener uses the members above
};

}  // namespace

const std::vector<TopicInfo>& known_topics() {
  static const std::vector<TopicInfo> topics = {
      {dds::topics::kSensorFrame, "exo::SensorFrame", dds::TopicClass::kRealTime, true},
      {dds::topics::kGaitPhase, "exo::GaitPhase", dds::TopicClass::kRealTime, true},
      {dds::topics::kIntentEstimate, "exo::IntentEstimate", dds::TopicClass::kRealTime, true},
      {dds::topics::kDesiredTrajectory, "exo::DesiredTrajectory", dds::TopicClass::kRealTime, true},
      {dds::topics::kJointCommand, "exo::JointCommand", dds::TopicClass::kRealTime, true},
      {dds::topics::kPolicy, "exo::Policy", dds::TopicClass::kState, false},
      {dds::topics::kIntentModel, "exo::IntentModel", dds::TopicClass::kState, false},
      {dds::topics::kCycleRecord, "exo::CycleRecord", dds::TopicClass::kRecord, false},
      {dds::topics::kServiceStatus, "exo::ServiceStatus", dds::TopicClass::kStatus, false},
  };
  return topics;
}

const TopicInfo* find_topic(const std::string& name) {
  for (const TopicInfo& t : known_topics()) {
    const std::string full = t.name;
    if (name == full || name == full.substr(full.find('/') + 1)) return &t;
  }
  return nullptr;
}

std::unique_ptr<Tap> make_tap(const TopicInfo& topic, dds::Participant& participant,
                              TapFormat format, dds::Wakeup* wakeup) {
  std::unique_ptr<Tap> tap;
  (void)visit_type(topic, [&]<typename PubSub>(std::type_identity<PubSub>) {
    tap = std::make_unique<TopicTap<PubSub>>(participant, topic, format, wakeup);
  });
  return tap;
}

}  // namespace exo::monitor
