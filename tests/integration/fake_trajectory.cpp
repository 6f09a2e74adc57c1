/// fake_trajectory: a stand-in for exo_trajectory in exo_learner's process test.
///
///   fake_trajectory --domain N --config LEARNER_YAML [--period-ms 10] [--mismatch-every 0]
///
/// Reads the `motion:` section of the learner's configuration (the same bounds), takes every
/// Policy, validates it with motion::PolicyValidator (an invalid one is counted and not used)
/// and switches at each leg's heel strike as exo_trajectory does (motion::PolicySwitch: a
/// rollout runs one cycle, then the leg's mean). Heel strikes alternate between the legs every
/// period; at each it publishes the CycleRecord of the cycle that ended (toy_walker.hpp: the
/// planned angle follows the policy, the intent a sine). With --mismatch-every K, every K-th
/// record of a known policy carries a wrong rollout id. Prints JSON lines on stdout: one per
/// injected mismatch, one per invalid policy, and a summary when stopped (SIGINT/SIGTERM).

#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "config/config.hpp"
#include "cycle_sample.hpp"
#include "dds/endpoints.hpp"
#include "exo_types/cycle_recordPubSubTypes.h"
#include "exo_types/policyPubSubTypes.h"
#include "motion/policy.hpp"
#include "motion/policy_switch.hpp"
#include "toy_walker.hpp"

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

exo::motion::Policy from_sample(const exo::Policy& s) {
  exo::motion::Policy p;
  p.policy_id = s.policy_id();
  p.rollout_id = s.rollout_id();
  p.update_count = s.update_count();
  p.exploring = s.exploring();
  auto copy = [](const std::vector<double>& v, exo::motion::BasisVector& out) {
    // Oversized vectors are truncated to the capacity; the validator then refuses the size.
    const auto n =
        static_cast<Eigen::Index>(std::min<std::size_t>(v.size(), exo::motion::kMaxBasis));
    out.resize(n);
    for (Eigen::Index k = 0; k < n; ++k) out[k] = v[static_cast<std::size_t>(k)];
  };
  for (std::size_t j = 0; j < exo::kJoints; ++j) {
    const exo::JointPolicy& src = s.joints()[j];
    exo::motion::JointPolicy& dst = p.joints[j];
    copy(src.shape_weights(), dst.shape_weights);
    copy(src.gain_weights(), dst.gain_weights);
    copy(src.shape_noise(), dst.shape_noise);
    copy(src.gain_noise(), dst.gain_noise);
    dst.goal_rad = src.goal_rad();
    dst.goal_noise_rad = src.goal_noise_rad();
  }
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  int domain = 0;
  std::string config_file;
  int period_ms = 10;
  int mismatch_every = 0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i];
    const std::string v = argv[i + 1];
    if (k == "--domain") {
      domain = std::atoi(v.c_str());
    } else if (k == "--config") {
      config_file = v;
    } else if (k == "--period-ms") {
      period_ms = std::atoi(v.c_str());
    } else if (k == "--mismatch-every") {
      mismatch_every = std::atoi(v.c_str());
    } else {
      std::fprintf(stderr, "fake_trajectory: unknown argument %s\n", k.c_str());
      return 2;
    }
  }
  signal(SIGINT, on_signal);
  signal(SIGTERM, on_signal);

  exo::motion::MotionConfig motion;
  {
    const exo::config::Document doc = exo::config::Document::load_file(config_file);
    if (auto m = doc.root().child_if("motion")) motion = exo::motion::MotionConfig::from_config(*m);
  }
  const exo::motion::PolicyValidator validator(motion);
  exo::motion::PolicySwitch sw(exo::motion::flat_policy(motion, exo::JointVector::Zero()),
                               motion.switching.after_rollout);

  exo::dds::DdsConfig dc;
  dc.domain_id = domain;
  dc.participant_name = "fake_trajectory";
  exo::dds::Participant participant(dc);
  exo::dds::Reader<exo::PolicyPubSubType> policies(participant, exo::dds::topics::kPolicy,
                                                   exo::dds::TopicClass::kState);
  exo::dds::Writer<exo::CycleRecordPubSubType> records(participant, exo::dds::topics::kCycleRecord,
                                                       exo::dds::TopicClass::kRecord);

  exo::Policy sample;
  exo::CycleRecord record;
  std::uint64_t published = 0;
  std::uint64_t injected = 0;
  std::uint64_t invalid = 0;
  std::uint64_t accepted = 0;
  std::uint64_t known = 0;
  std::array<std::uint64_t, exo::kLegs> cycle_index{};
  std::size_t leg = 0;
  // Records written before the learner's reader matched would be lost unseen.
  for (int i = 0; i < 1000 && records.counters().readers_matched.load() == 0 && !g_stop.load();
       ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  auto next = std::chrono::steady_clock::now();
  while (!g_stop.load()) {
    next += std::chrono::milliseconds(period_ms);
    std::this_thread::sleep_until(next);
    // Policies that arrived during the step are pending before this heel strike.
    while (policies.take(sample)) {
      const exo::motion::Policy p = from_sample(sample);
      const exo::motion::PolicyCheck check = validator.check(p);
      if (!check.ok()) {
        ++invalid;
        std::printf("{\"invalid_policy\":%u,\"reason\":\"%s\"}\n", p.policy_id,
                    exo::motion::to_string(check).c_str());
        std::fflush(stdout);
        continue;
      }
      ++accepted;
      sw.offer(p);
    }

    const exo::motion::Policy& active = sw.active(static_cast<exo::Leg>(leg));
    const exo::learning::GaitCycle cycle =
        exo::learner::testing::toy_cycle(motion, active, static_cast<std::uint8_t>(leg));
    record.policy_id(active.policy_id);
    record.rollout_id(active.rollout_id);
    record.leg(static_cast<std::uint8_t>(leg));
    record.cycle_index(cycle_index[leg]++);
    record.duration_ns(static_cast<long long>(2 * period_ms) * 1'000'000);
    exo::learner::testing::fill_points(cycle, record);
    if (active.policy_id != 0) {
      ++known;
      if (mismatch_every > 0 && known % static_cast<std::uint64_t>(mismatch_every) == 0) {
        record.rollout_id(active.rollout_id + 100000);
        ++injected;
        std::printf("{\"injected_mismatch\":%lu,\"policy_id\":%u}\n",
                    static_cast<unsigned long>(injected), active.policy_id);
        std::fflush(stdout);
      }
    }
    (void)records.write(record);
    ++published;
    (void)sw.on_cycle_boundary(static_cast<exo::Leg>(leg));
    leg ^= 1u;
  }
  // CycleRecord is reliable: the last records may still be unacknowledged when the loop ends,
  // and a writer that is deleted first never delivers them. Wait for the learner's acks.
  (void)records.get()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(5, 0));
  std::printf(
      "{\"summary\":true,\"records\":%lu,\"injected_mismatch\":%lu,\"policies_accepted\":%lu,"
      "\"policies_invalid\":%lu}\n",
      static_cast<unsigned long>(published), static_cast<unsigned long>(injected),
      static_cast<unsigned long>(accepted), static_cast<unsigned long>(invalid));
  std::fflush(stdout);
  return 0;
}
