/// test_commander: a stand-in controller for the CAN I/O tests. For every SensorFrame it
/// publishes a JointCommand with the frame's seq and stamp:
///   torque_j = amplitude * sin(2 pi f t) + offset   (f = --hz, t from the frame stamp)
/// so a test can send torques above the clamp, or NaN (--nan-after-s), and kill it.
/// On SIGUSR1 it dies by SIGKILL right after its next JointCommand, having printed that
/// command's seq and the time: a test knows exactly which command was the last one.
///
///   test_commander --domain D [--amplitude 100] [--offset 0] [--hz 1] [--nan-after-s T]

#include <signal.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "dds/endpoints.hpp"
#include "exo_types/joint_commandPubSubTypes.h"
#include "exo_types/sensor_framePubSubTypes.h"
#include "rt/clock.hpp"

namespace exo {
namespace {

std::atomic<bool> g_die_after_next_command{false};

void on_sigusr1(int) { g_die_after_next_command.store(true); }

int commander_main(int argc, char** argv) {
  int domain = 0;
  double amplitude = 100.0, offset = 0.0, hz = 1.0, nan_after_s = -1.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i];
    const double v = std::stod(argv[i + 1]);
    if (k == "--domain")
      domain = static_cast<int>(v);
    else if (k == "--amplitude")
      amplitude = v;
    else if (k == "--offset")
      offset = v;
    else if (k == "--hz")
      hz = v;
    else if (k == "--nan-after-s")
      nan_after_s = v;
    else {
      std::fprintf(stderr, "test_commander: unknown option %s\n", k.c_str());
      return 2;
    }
  }
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  struct sigaction sa {};
  sa.sa_handler = on_sigusr1;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGUSR1, &sa, nullptr);
  dds::DdsConfig c;
  c.domain_id = domain;
  c.participant_name = "test_commander";
  dds::Participant participant(c);
  dds::Wakeup wake;
  dds::Reader<exo::SensorFramePubSubType> frames(participant, dds::topics::kSensorFrame,
                                                 dds::TopicClass::kRealTime, &wake);
  dds::Writer<exo::JointCommandPubSubType> commands(participant, dds::topics::kJointCommand,
                                                    dds::TopicClass::kRealTime);
  exo::SensorFrame f;
  exo::JointCommand cmd;
  const std::int64_t start = rt::now_ns();
  std::uint64_t n = 0;
  for (;;) {
    (void)dds::Wakeup::wait_any({wake.fd()}, 100'000'000);
    wake.drain();
    while (frames.take(f)) {
      const double t = rt::ns_to_s(f.source_stamp_ns());
      const bool nan = nan_after_s >= 0 && rt::ns_to_s(rt::now_ns() - start) > nan_after_s;
      cmd.seq(f.seq());
      cmd.source_stamp_ns(f.source_stamp_ns());
      for (std::size_t j = 0; j < 4; ++j) {
        cmd.torque_nm()[j] =
            nan ? std::numeric_limits<double>::quiet_NaN()
                : amplitude * std::sin(2.0 * M_PI * hz * t + static_cast<double>(j)) + offset;
      }
      cmd.mode(exo::MODE_IMPEDANCE);
      (void)commands.write(cmd);
      if (g_die_after_next_command.load()) {
        std::printf("{\"event\":\"sigkill\",\"seq\":%llu,\"mono_ns\":%lld}\n",
                    static_cast<unsigned long long>(f.seq()), static_cast<long long>(rt::now_ns()));
        std::fflush(stdout);
        ::raise(SIGKILL);
      }
      if (++n == 1)
        std::printf("{\"event\":\"first_command\",\"seq\":%llu}\n",
                    static_cast<unsigned long long>(f.seq()));
    }
  }
}

}  // namespace
}  // namespace exo

int main(int argc, char** argv) { return exo::commander_main(argc, argv); }
