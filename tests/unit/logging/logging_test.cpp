#include <gtest/gtest.h>

#include <spdlog/sinks/ostream_sink.h>

#include <atomic>
#include <sstream>
#include <string>
#include <thread>

#include "alloc_counter.hpp"
#include "logging/logging.hpp"
#include "logging/rt_log.hpp"

namespace exo::logging {
namespace {

TEST(RateLimiter, LetsOneThroughPerIntervalAndCountsTheRest) {
  RateLimiter limiter(1000);
  std::uint64_t suppressed = 99;
  EXPECT_TRUE(limiter.allow(0, suppressed));
  EXPECT_EQ(suppressed, 0u);
  for (int t = 1; t < 1000; t += 100) EXPECT_FALSE(limiter.allow(t, suppressed));
  EXPECT_TRUE(limiter.allow(1000, suppressed));
  EXPECT_EQ(suppressed, 10u);
}

std::shared_ptr<spdlog::logger> capture(std::ostringstream& out) {
  auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(out);
  auto logger = std::make_shared<spdlog::logger>("test", sink);
  logger->set_pattern("%l %v");
  return logger;
}

TEST(RtLog, FormatsEventsOffTheRealTimeThreadRateLimited) {
  RtLog log(1'000'000'000);
  log.define(1, spdlog::level::warn,
             "event=deadline_missed topic=SensorFrame seq={i0} age_ms={d0}");
  std::ostringstream out;
  auto logger = capture(out);
  {
    test::AllocScope scope;  // recording is the real-time part: no allocation
    for (int i = 0; i < 100; ++i) EXPECT_TRUE(log.record(1, i * 1000, 40 + i, 0, 2.5));
    EXPECT_EQ(scope.stop(), 0u);
  }
  EXPECT_EQ(log.drain(*logger), 1u);  // 100 events within 1 s: one line
  EXPECT_NE(out.str().find("warning event=deadline_missed topic=SensorFrame seq=40 age_ms=2.5"),
            std::string::npos)
      << out.str();
  log.record(1, 2'000'000'000, 7);
  EXPECT_EQ(log.drain(*logger), 1u);
  EXPECT_NE(out.str().find("seq=7 age_ms=0 repeated=99"), std::string::npos) << out.str();
}

TEST(RtLog, FullRingDropsAndReportsDrops) {
  RtLog log;
  log.define(2, spdlog::level::info, "event=x");
  int accepted = 0;
  for (int i = 0; i < 5000; ++i) accepted += log.record(2, i) ? 1 : 0;
  EXPECT_EQ(accepted, 1024);
  EXPECT_EQ(log.dropped(), 5000u - 1024u);
  std::ostringstream out;
  auto logger = capture(out);
  (void)log.drain(*logger);
  EXPECT_NE(out.str().find("event=rt_log_ring_full dropped=3976"), std::string::npos) << out.str();
}

TEST(RtLog, TwoThreadsPassEveryEventInOrder) {
  // As in the runner: the real-time thread records while the status thread drains. Without a
  // rate limit every event is one line; the producer retries on a full ring, so none is lost.
  RtLog log(0);
  log.define(3, spdlog::level::info, "event=tick seq={i0}");
  std::ostringstream out;
  auto logger = capture(out);
  constexpr int kEvents = 20000;
  std::atomic<bool> done{false};
  std::thread producer([&] {
    for (int i = 0; i < kEvents; ++i) {
      while (!log.record(3, i, i)) std::this_thread::yield();
    }
    done.store(true, std::memory_order_release);
  });
  std::size_t lines = 0;
  while (!done.load(std::memory_order_acquire)) lines += log.drain(*logger);
  producer.join();
  lines += log.drain(*logger);
  EXPECT_EQ(lines, static_cast<std::size_t>(kEvents));
  std::istringstream in(out.str());
  std::string line;
  int next = 0;
  while (std::getline(in, line)) {
    if (line.find("event=tick") == std::string::npos) continue;  // ring-full reports
    ASSERT_EQ(line, "info event=tick seq=" + std::to_string(next));
    ++next;
  }
  EXPECT_EQ(next, kEvents);
}

TEST(LogConfig, RejectsUnknownLevel) {
  auto doc = config::Document::from_string("level: loud\n", "log.yaml");
  EXPECT_THROW(LogConfig::from_config(doc.root()), config::ConfigError);
}

}  // namespace
}  // namespace exo::logging
