/// test_trajectory_source: a stand-in for exo_trajectory in the exo_impedance tests. For every
/// SensorFrame it publishes a DesiredTrajectory with the frame's seq and stamp: the measured
/// motion as the desired one (q_d = q, qd_d = qd, qdd_d = 0) with K_P = --kp and
/// K_D = sqrt(K_P), policy and rollout ids 1 / 0 for both legs. So the impedance torque is the
/// computed-torque feed-forward u_com plus the damping about the measured velocity.
///
///   test_trajectory_source --domain D [--kp 50] [--fifo PRIORITY]
///
/// --fifo runs the whole process (every thread, DDS's too) under SCHED_FIFO, as the real-time
/// services run; refused, it goes on under the default policy and says so on stderr.
///
/// Prints {"event":"first_trajectory","seq":N} once; runs until killed.

#include <sched.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "dds/endpoints.hpp"
#include "exo_types/desired_trajectoryPubSubTypes.h"
#include "exo_types/sensor_framePubSubTypes.h"

namespace exo {
namespace {

int source_main(int argc, char** argv) {
  int domain = 0;
  double kp = 50.0;
  int fifo = 0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i];
    const double v = std::stod(argv[i + 1]);
    if (k == "--domain") {
      domain = static_cast<int>(v);
    } else if (k == "--kp") {
      kp = v;
    } else if (k == "--fifo") {
      fifo = static_cast<int>(v);
    } else {
      std::fprintf(stderr, "test_trajectory_source: unknown option %s\n", k.c_str());
      return 2;
    }
  }
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  if (fifo > 0) {
    sched_param p{};
    p.sched_priority = fifo;
    // Before the participant: the threads Fast DDS starts inherit the policy.
    if (sched_setscheduler(0, SCHED_FIFO, &p) != 0)
      std::fprintf(stderr, "test_trajectory_source: SCHED_FIFO refused\n");
  }
  dds::DdsConfig c;
  c.domain_id = domain;
  c.participant_name = "test_trajectory_source";
  dds::Participant participant(c);
  dds::Wakeup wake;
  dds::Reader<exo::SensorFramePubSubType> frames(participant, dds::topics::kSensorFrame,
                                                 dds::TopicClass::kRealTime, &wake);
  dds::Writer<exo::DesiredTrajectoryPubSubType> trajectories(
      participant, dds::topics::kDesiredTrajectory, dds::TopicClass::kRealTime);
  exo::SensorFrame f;
  exo::DesiredTrajectory t;
  t.policy_id({1, 1});
  t.rollout_id({0, 0});
  std::uint64_t n = 0;
  for (;;) {
    (void)dds::Wakeup::wait_any({wake.fd()}, 100'000'000);
    wake.drain();
    while (frames.take(f)) {
      t.seq(f.seq());
      t.source_stamp_ns(f.source_stamp_ns());
      for (std::size_t j = 0; j < 4; ++j) {
        t.q_d_rad()[j] = f.q_rad()[j];
        t.qd_d_rad_s()[j] = f.qd_rad_s()[j];
        t.qdd_d_rad_s2()[j] = 0.0;
        t.kp_nm_per_rad()[j] = kp;
        t.kd_nm_s_per_rad()[j] = std::sqrt(kp);
      }
      (void)trajectories.write(t);
      if (++n == 1)
        std::printf("{\"event\":\"first_trajectory\",\"seq\":%llu}\n",
                    static_cast<unsigned long long>(f.seq()));
    }
  }
}

}  // namespace
}  // namespace exo

int main(int argc, char** argv) { return exo::source_main(argc, argv); }
