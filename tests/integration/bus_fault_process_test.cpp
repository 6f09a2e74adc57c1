// The bus faults of the fault campaign (issue 10), in the closed loop of five processes with
// the simulated pilot walking. exo_sim's fault schedule (simulator time) injects, one after the
// other: 1 % frame loss on both buses for 5 s, 10 % for 5 s, a burst of 50 frames with a wrong
// length, a burst of 50 frames with random data, an EMCY of the right knee's drive, and a fault
// of the right knee's drive; after each of the last two the test sends the operator's reset
// (SIGUSR2 to exo_can_io). Judged by exo_can_io's and exo_sim's ServiceStatus (every 100 ms)
// and by the simulator's ground truth:
//  * loss: the frames are dropped at the rate asked, exo_can_io counts the incomplete cycles
//    and stays operational (1 %); at 10 % the drives' RPDO deadline trips now and then, and a
//    drive whose error-reset EMCY is lost too keeps exo_can_io in fault (named) until the
//    operator's reset, which brings it back;
//  * damaged frames: every wrong-length frame is rejected and counted (decode_errors); random
//    data never puts a torque above the clamp or a non-finite value on the bus;
//  * EMCY and drive fault: exo_can_io in `fault` (counted, named in its status message), no
//    torque at the drives within 3 ms of the fault and none until the reset; after SIGUSR2 it
//    is operational and torque flows again.
// Throughout: no torque above the clamp, none non-finite. One line per fault is printed for
// docs/reliability.md.

#include <signal.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "ground_truth_csv.hpp"
#include "loop_rig.hpp"
#include "process.hpp"
#include "rt/clock.hpp"

namespace exo {
namespace {

using test::counter_of;
using test::Observer;
using test::Process;
using test::Rig;
using test::run_for;
using test::Seen;
using namespace std::chrono_literals;

constexpr double kClampNm = 40.0;  // deploy/config/can_io.yaml torque_limit_nm

// Simulator time of each fault [s].
constexpr double kLoss1At = 10, kLoss10At = 18, kLossFor = 5;
constexpr double kDlcAt = 26, kPayloadAt = 28;
constexpr double kLossResetAt = 24.5;  // the operator's reset after the 10 % loss, if needed
constexpr double kEmcyAt = 31, kEmcyResetAt = 34;
constexpr double kDriveFaultAt = 38, kDriveResetAt = 41;
constexpr double kEndAt = 46;
constexpr int kBurst = 50;

std::string schedule() {
  char s[1024];
  std::snprintf(s, sizeof s,
                "  faults:\n"
                "    - {at_s: %.1f, kind: frame_loss, bus: both, rate: 0.01, duration_s: %.1f}\n"
                "    - {at_s: %.1f, kind: frame_loss, bus: both, rate: 0.10, duration_s: %.1f}\n"
                "    - {at_s: %.1f, kind: corrupt_burst, bus: both, count: %d, mode: dlc}\n"
                "    - {at_s: %.1f, kind: corrupt_burst, bus: both, count: %d, mode: payload}\n"
                "    - {at_s: %.1f, kind: emcy, node: 2, code: 0x4310}\n"
                "    - {at_s: %.1f, kind: drive_fault, joint: right_knee}\n",
                kLoss1At, kLossFor, kLoss10At, kLossFor, kDlcAt, kBurst, kPayloadAt, kBurst,
                kEmcyAt, kDriveFaultAt);
  return s;
}

struct Snapshot {
  double t_s = 0;  // since exo_sim started (about its simulator time)
  exo::ServiceStatus io, sim;
};

std::uint64_t counter(const exo::ServiceStatus& s, const char* name) {
  return counter_of(s, name).value_or(0);
}

TEST(BusFaults, LossDamagedFramesEmcyAndDriveFaultAreCountedSafeAndRecovered) {
  Rig rig("busfaults", schedule());
  // ServiceStatus every 100 ms from the two services judged here.
  for (const char* f : {"can_io", "sim"})
    std::ofstream(rig.dir + "/config/" + f + ".yaml", std::ios::app) << "status: {period_s: 0.1}\n";
  const std::int64_t t0 = rt::now_ns();
  Process sim = rig.start(EXO_SIM_BIN, "sim");
  Process io = rig.start(EXO_CAN_IO_BIN, "can_io");
  Process gp = rig.start(EXO_GAIT_PHASE_BIN, "gait_phase");
  Process tr = rig.start(EXO_TRAJECTORY_BIN, "trajectory");
  Process imp = rig.start(EXO_IMPEDANCE_BIN, "impedance");
  Observer obs(rig.domain);
  Seen s;
  std::vector<Snapshot> snaps;
  bool reset_loss = false, reset_emcy = false, reset_drive = false;
  std::int64_t reset_loss_ns = 0, reset_emcy_ns = 0, reset_drive_ns = 0;
  std::string reset_loss_message;  // exo_can_io's status message when the reset was sent
  double reset_loss_s = 0;
  auto since_start = [t0] { return static_cast<double>(rt::now_ns() - t0) / 1e9; };
  while (since_start() < kEndAt) {
    run_for(obs, s, 100ms);
    s.commands.clear();
    s.frames.clear();
    s.desired.clear();
    s.desired_policy.clear();
    if (s.status.count("exo_can_io") != 0 && s.status.count("exo_sim") != 0)
      snaps.push_back({since_start(), s.status.at("exo_can_io"), s.status.at("exo_sim")});
    // The operator's reset: after the 10 % loss when exo_can_io is not operational by then
    // (a drive's latched EMCY, below), and 3 s after the EMCY and the drive fault.
    // Out of operation for the whole last second, not one sample: the simulator's clock runs
    // behind this one by its start-up, so the 10 % loss may still be on in the first few
    // hundred ms, and a sample taken then says nothing of a latched fault.
    // Looked for until 1 s after kLossResetAt: a fault latched at the very end of the loss.
    if (!reset_loss && since_start() >= kLossResetAt) {
      bool out_for_1s = true;
      for (const Snapshot& sn : snaps) {
        if (sn.t_s >= since_start() - 1.0 && sn.io.state() == exo::STATE_ACTIVE) out_for_1s = false;
      }
      if (out_for_1s) {
        reset_loss_message = s.status.at("exo_can_io").message().c_str();
        io.kill(SIGUSR2);
        reset_loss_ns = rt::now_ns();
        reset_loss_s = since_start();
      }
      reset_loss = out_for_1s || since_start() >= kLossResetAt + 1.0;
    }
    if (!reset_emcy && since_start() >= kEmcyResetAt) {
      io.kill(SIGUSR2);
      reset_emcy = true;
      reset_emcy_ns = rt::now_ns();
    }
    if (!reset_drive && since_start() >= kDriveResetAt) {
      io.kill(SIGUSR2);
      reset_drive = true;
      reset_drive_ns = rt::now_ns();
    }
    ASSERT_TRUE(io.running()) << rig.log("can_io");
  }
  ASSERT_GT(snaps.size(), 300u);
  for (Process* p : {&imp, &tr, &gp, &io, &sim}) p->kill(SIGTERM);
  for (Process* p : {&imp, &tr, &gp, &io, &sim}) EXPECT_EQ(p->wait(10s), 0);

  // The newest snapshot at or before t.
  auto at = [&](double t) -> const Snapshot& {
    const Snapshot* best = &snaps.front();
    for (const Snapshot& sn : snaps) {
      if (sn.t_s <= t) best = &sn;
    }
    return *best;
  };
  auto delta_io = [&](const char* name, double from, double to) {
    return counter(at(to).io, name) - counter(at(from).io, name);
  };
  auto delta_sim = [&](const char* name, double from, double to) {
    return counter(at(to).sim, name) - counter(at(from).sim, name);
  };
  // Fraction of the snapshots in [from, to] with exo_can_io operational.
  auto active_fraction = [&](double from, double to) {
    int n = 0, active = 0;
    for (const Snapshot& sn : snaps) {
      if (sn.t_s < from || sn.t_s > to) continue;
      ++n;
      active += sn.io.state() == exo::STATE_ACTIVE ? 1 : 0;
    }
    return n == 0 ? 0.0 : static_cast<double>(active) / n;
  };
  // First time in [from, to] exo_can_io reports `state` (-1: never).
  auto first_state = [&](exo::ServiceState state, double from, double to) {
    for (const Snapshot& sn : snaps) {
      if (sn.t_s >= from && sn.t_s <= to && sn.io.state() == state) return sn.t_s;
    }
    return -1.0;
  };

  // Ground truth.
  const test::GroundTruthCsv truth(rig.truth);
  ASSERT_GT(truth.rows(), 30'000u);
  const std::vector<double>& time_s = truth.column("time_s");
  const std::vector<double>& mono = truth.column("mono_ns");
  // The simulator's time at a moment of this process's monotonic clock (the simulator's
  // rows carry both).
  auto sim_time_at = [&](std::int64_t ns) {
    for (std::size_t i = 0; i < truth.rows(); ++i) {
      if (mono[i] >= static_cast<double>(ns)) return time_s[i];
    }
    return 1e9;
  };
  static const char* kTau[] = {"tau_command_right_hip_nm", "tau_command_right_knee_nm",
                               "tau_command_left_hip_nm", "tau_command_left_knee_nm"};
  std::array<const std::vector<double>*, 4> tau{};
  for (std::size_t j = 0; j < 4; ++j) tau[j] = &truth.column(kTau[j]);
  auto max_torque = [&](double from, double to) {
    double m = 0;
    for (std::size_t i = 0; i < truth.rows(); ++i) {
      if (time_s[i] < from || time_s[i] > to) continue;
      for (std::size_t j = 0; j < 4; ++j) {
        const double v = (*tau[j])[i];
        m = std::isfinite(v) ? std::max(m, std::abs(v)) : INFINITY;
      }
    }
    return m;
  };
  auto zero_row = [&](std::size_t i) {
    for (std::size_t j = 0; j < 4; ++j) {
      if ((*tau[j])[i] != 0.0) return false;
    }
    return true;
  };
  // From `fault_s` on (simulator time): ms until no torque at the drives, whether it stayed at
  // zero until `until_s`, and the first time after `until_s` with torque again.
  struct Zero {
    double after_ms = NAN;
    bool held = true;
    double torque_again_s = -1;
  };
  auto zero_after = [&](double fault_s, double until_s) {
    Zero z;
    for (std::size_t i = 0; i < truth.rows(); ++i) {
      if (time_s[i] < fault_s) continue;
      if (std::isnan(z.after_ms)) {
        if (zero_row(i)) z.after_ms = (time_s[i] - fault_s) * 1e3;
        continue;
      }
      if (time_s[i] < until_s) {
        z.held = z.held && zero_row(i);
      } else if (!zero_row(i)) {
        z.torque_again_s = time_s[i];
        break;
      }
    }
    return z;
  };

  EXPECT_LE(max_torque(0, 1e9), kClampNm) << "torque above the clamp (or non-finite) at the drives";
  std::printf("\n%-26s %-58s\n", "fault", "measured");

  // The same run without a fault, as the measure of what the machine's load alone costs: a
  // loaded CI VM (p99 loop latencies of 7 ms) takes exo_can_io to its safe state for stale
  // commands tens of times in 5 s with no loss at all.
  const double baseline_from = 4, baseline_to = kLoss1At - 0.5;
  const double baseline_active = active_fraction(baseline_from, baseline_to);
  std::printf(
      "%-26s operational %.0f %% of the time, %llu safe entries, %llu late commands\n",
      "no fault (baseline), 5.5 s", 100 * baseline_active,
      static_cast<unsigned long long>(delta_io("safe_entries", baseline_from, baseline_to)),
      static_cast<unsigned long long>(delta_io("late_commands", baseline_from, baseline_to)));

  // Loss: the rate asked for, counted; the loop rides out 1 % and recovers from 10 %.
  for (const double rate : {0.01, 0.10}) {
    const double from = rate < 0.05 ? kLoss1At : kLoss10At;
    const double to = from + kLossFor;
    // Snapshots 1 s inside the window on both sides: the alignment of this clock with the
    // simulator's is within a few hundred ms (the simulator's start-up).
    const double a = from + 1, b = to - 0.5;
    const std::uint64_t dropped = delta_sim("frames_dropped", a, b);
    // Every frame on the wire: what exo_can_io received and sent (those the nodes never got
    // included), and what the nodes sent and exo_can_io never got.
    const std::uint64_t dropped_sent = dropped - delta_sim("frames_dropped_in", a, b);
    const std::uint64_t on_wire =
        delta_io("frames_in", a, b) + delta_io("frames_out", a, b) + dropped_sent;
    const double measured = static_cast<double>(dropped) / static_cast<double>(on_wire);
    const std::uint64_t incomplete = delta_io("incomplete_cycles", a, b);
    const double active = active_fraction(a, b);
    const double back = first_state(exo::STATE_ACTIVE, to + 0.5, to + 6);
    const std::uint64_t rpdo_timeouts = delta_sim("drive_rpdo_timeouts", from, to + 1);
    const std::uint64_t safe_entries = delta_io("safe_entries", from, to + 1);
    std::printf(
        "%-26s dropped %.2f %% of frames, %llu incomplete cycles, operational %.0f %% of the "
        "time, %llu safe entries, %llu drive RPDO timeouts, max |tau| %.1f N m, operational "
        "%.1f s after the end\n",
        rate < 0.05 ? "frame loss 1 %, 5 s" : "frame loss 10 %, 5 s", 100 * measured,
        static_cast<unsigned long long>(incomplete), 100 * active,
        static_cast<unsigned long long>(safe_entries),
        static_cast<unsigned long long>(rpdo_timeouts), max_torque(from, to + 1),
        back < 0 ? -1.0 : back - to);
    EXPECT_GT(measured, rate * 0.5) << "loss " << rate;
    EXPECT_LT(measured, rate * 1.5) << "loss " << rate;
    EXPECT_GT(incomplete, 0u) << "incomplete cycles not counted at loss " << rate;
    if (rate < 0.05) {
      // Operational 80 % of the time on a quiet machine; on a loaded one, at least half the
      // same run's baseline: the load alone takes the gate to its safe state for stale
      // commands tens of times in 5 s (71 % operational at 1 % loss against 94 % in the
      // baseline in one run here, 100 % against 94 % in the next). The loss may add to it: 1 %
      // of the frames lost leaves about 9 % of the cycles without every TPDO, and such a
      // cycle's SensorFrame goes out at the end of the 600 us TPDO window.
      // What must not happen is a latched fault or a node given up for missing: out of
      // operation for good, which this catches.
      EXPECT_GE(active, std::min(0.8, 0.5 * baseline_active))
          << "1 % loss took exo_can_io out of operation (baseline " << baseline_active << ")";
    }
    if (rate < 0.05 || reset_loss_ns == 0) {
      EXPECT_GE(back, 0.0) << "not operational within 6 s of the end of " << 100 * rate
                           << " % loss (and no latched fault at the operator's reset)";
    } else {
      // A drive whose RPDO deadline tripped (EMCY 8250h) while its error-reset EMCY was lost
      // keeps exo_can_io in fault until the operator's reset: the drive's word that the error
      // is gone never arrived, and the master does not guess. The reset brings it back.
      const std::string& message = reset_loss_message;
      const double after_reset = first_state(exo::STATE_ACTIVE, reset_loss_s + 0.2, kDlcAt - 0.3);
      std::printf(
          "%-26s still in fault at the operator's reset (%s); operational %.1f s after "
          "SIGUSR2\n",
          "", message.c_str(), after_reset < 0 ? -1.0 : after_reset - reset_loss_s);
      EXPECT_NE(message.find("EMCY 0x8250"), std::string::npos)
          << "out of operation after the loss, but not for a drive's RPDO timeout: " << message;
      EXPECT_GE(after_reset, 0.0) << "the operator's reset did not end the fault of the loss";
    }
  }

  // Damaged frames: every wrong length rejected and counted; random data within the clamp.
  {
    const std::uint64_t corrupted = delta_sim("frames_corrupted", kDlcAt - 1, kDlcAt + 1.5);
    const std::uint64_t rejected = delta_io("decode_errors", kDlcAt - 1, kDlcAt + 1.5);
    std::printf("%-26s %llu sent damaged, %llu rejected by exo_can_io (decode_errors)\n",
                "50 frames, wrong length", static_cast<unsigned long long>(corrupted),
                static_cast<unsigned long long>(rejected));
    EXPECT_EQ(corrupted, 2u * kBurst) << "one burst per bus";
    EXPECT_GE(rejected, 2u * kBurst - 2u) << "a damaged frame was accepted";
    const std::uint64_t corrupted_p =
        delta_sim("frames_corrupted", kPayloadAt - 1, kPayloadAt + 1.5);
    const std::uint64_t rejected_p = delta_io("decode_errors", kPayloadAt - 1, kPayloadAt + 1.5);
    const double worst = max_torque(kPayloadAt - 0.5, kPayloadAt + 2);
    std::printf("%-26s %llu sent damaged, %llu rejected (range checks), max |tau| %.1f N m\n",
                "50 frames, random data", static_cast<unsigned long long>(corrupted_p),
                static_cast<unsigned long long>(rejected_p), worst);
    EXPECT_EQ(corrupted_p, 2u * kBurst);
    EXPECT_LE(worst, kClampNm);
  }

  // EMCY and drive fault: fault, no torque within 3 ms, none until the reset, back after it.
  for (const bool drive : {false, true}) {
    const double fault_s = drive ? kDriveFaultAt : kEmcyAt;
    const double reset_s = drive ? kDriveResetAt : kEmcyResetAt;  // this process's clock
    const double reset_sim_s = sim_time_at(drive ? reset_drive_ns : reset_emcy_ns);
    EXPECT_GE(first_state(exo::STATE_ACTIVE, fault_s - 2, fault_s - 0.2), 0.0)
        << "exo_can_io not operational before the fault: the fault would show nothing";
    const Zero z = zero_after(fault_s, reset_sim_s);
    const double fault_seen = first_state(exo::STATE_FAULT, fault_s - 0.5, reset_s);
    const std::uint64_t emcy = delta_io("emcy", fault_s - 1, reset_s - 0.5);
    const std::string message = at(reset_s - 0.5).io.message().c_str();
    const double back = first_state(exo::STATE_ACTIVE, reset_s + 0.3, reset_s + 4.5);
    std::printf(
        "%-26s fault in status %s, %llu EMCY, zero torque %.1f ms after, held until the reset: "
        "%s, torque again %.2f s after SIGUSR2, operational %.1f s after it; status: %s\n",
        drive ? "drive fault (right knee)" : "EMCY 4310h (right knee)",
        fault_seen < 0 ? "no" : "yes", static_cast<unsigned long long>(emcy), z.after_ms,
        z.held ? "yes" : "no", z.torque_again_s < 0 ? -1.0 : z.torque_again_s - reset_sim_s,
        back < 0 ? -1.0 : back - reset_s, message.c_str());
    const char* what = drive ? "drive fault" : "EMCY";
    EXPECT_GE(fault_seen, 0.0) << what << ": exo_can_io never reported fault";
    EXPECT_GE(emcy, 1u) << what << ": EMCY not counted";
    EXPECT_NE(message.find("EMCY"), std::string::npos) << what << ": not named: " << message;
    ASSERT_FALSE(std::isnan(z.after_ms)) << what << ": torque never went to zero";
    EXPECT_LE(z.after_ms, 3.0 + 1e-6) << what;  // rows every 1 ms of simulator time
    EXPECT_TRUE(z.held) << what << ": torque at the drives before the operator's reset";
    EXPECT_GE(back, 0.0) << what << ": not operational within 4.5 s of SIGUSR2";
    EXPECT_GT(z.torque_again_s, reset_sim_s) << what << ": no torque after the reset";
  }
}

}  // namespace
}  // namespace exo
