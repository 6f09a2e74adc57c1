#include "dds/qos.hpp"

#include <algorithm>

namespace exo::dds {

namespace fdds = eprosima::fastdds::dds;

const TopicClassQos& class_qos(const QosConfig& config, TopicClass cls) {
  switch (cls) {
    case TopicClass::kRealTime:
      return config.realtime;
    case TopicClass::kState:
      return config.state;
    case TopicClass::kRecord:
      return config.records;
    case TopicClass::kStatus:
      return config.status;
  }
  return config.realtime;
}

namespace {

eprosima::fastrtps::Duration_t ms(std::int64_t v) {
  return eprosima::fastrtps::Duration_t(static_cast<int32_t>(v / 1000),
                                        static_cast<uint32_t>((v % 1000) * 1'000'000));
}

template <typename Qos>
void common(Qos& q, const TopicClassQos& c, TopicClass cls) {
  const bool reliable = cls == TopicClass::kState || cls == TopicClass::kRecord;
  q.reliability().kind =
      reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind = cls == TopicClass::kState ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS
                                                  : fdds::VOLATILE_DURABILITY_QOS;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = c.history_depth;
  if (c.deadline_ms > 0) q.deadline().period = ms(c.deadline_ms);
  if (c.liveliness_lease_ms > 0) {
    q.liveliness().kind = fdds::AUTOMATIC_LIVELINESS_QOS;
    q.liveliness().lease_duration = ms(c.liveliness_lease_ms);
    // Assert well inside the lease so one late assertion does not flip the writer to lost.
    q.liveliness().announcement_period = ms(std::max<std::int64_t>(1, c.liveliness_lease_ms / 4));
  }
  // Data-sharing is AUTO by default in Fast DDS 2.9 for bounded plain types and can drop samples
  // with keep-last 1; it is chosen explicitly here (docs/architecture.md).
  if (c.data_sharing == DataSharing::kOn) {
    q.data_sharing().automatic();
  } else {
    q.data_sharing().off();
  }
  q.endpoint().history_memory_policy =
      eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
}

}  // namespace

fdds::DataWriterQos writer_qos(const QosConfig& config, TopicClass cls) {
  fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
  common(q, class_qos(config, cls), cls);
  if (cls == TopicClass::kRealTime || cls == TopicClass::kStatus) {
    // Synchronous publication: the sample leaves from the calling thread (the publisher
    // thread, the status thread), no hand-over to Fast DDS's asynchronous thread. Status
    // (small, 1 Hz) must not use it: in a real-time participant that thread inherits the io
    // priority, and Fast DDS 2.9's flow controller spins on it (perf: mutex lock/unlock in
    // FlowControllerImpl) while a reader lags, which starved every SCHED_OTHER thread of the
    // machine for up to the RT throttling limit (950 ms) - docs/architecture.md.
    q.publish_mode().kind = fdds::SYNCHRONOUS_PUBLISH_MODE;
  } else {
    // Large, reliable samples (IntentModel, CycleRecord) may need fragmenting over UDP.
    q.publish_mode().kind = fdds::ASYNCHRONOUS_PUBLISH_MODE;
  }
  return q;
}

fdds::DataReaderQos reader_qos(const QosConfig& config, TopicClass cls) {
  fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
  TopicClassQos c = class_qos(config, cls);
  // Real-time readers keep a few samples: the writer keeps only the newest, but a reader whose
  // listener thread is delayed past one period would otherwise lose the one before
  // (measured: 4.7 % of SensorFrames lost by a keep-last-1 reader on a loaded machine).
  if (cls == TopicClass::kRealTime)
    c.history_depth = std::max(c.history_depth, kRealTimeReaderDepth);
  common(q, c, cls);
  // Preallocate the reader's sample storage for its whole depth: no growth while running.
  q.resource_limits().max_instances = 1;
  q.resource_limits().max_samples_per_instance = c.history_depth;
  q.resource_limits().max_samples = c.history_depth;
  q.resource_limits().allocated_samples = c.history_depth;
  q.reader_resource_limits().outstanding_reads_allocation.initial = 2;
  return q;
}

}  // namespace exo::dds
