// The fault campaign of the real-time services (issue 10), CI-sized: the closed loop of five
// processes as deployed (exo_sim -> exo_can_io -> exo_gait_phase -> exo_trajectory ->
// exo_impedance -> exo_can_io), the simulated pilot walking. Each real-time service in turn is
// stopped for 50 ms (SIGSTOP, SIGCONT), then killed (SIGKILL) and restarted. The simulator's
// ground truth (what the drives received, on the simulator's clock) and a DDS observer judge:
//  * safe state: how long after the last good input the known safe state was applied. Where
//    the drives must go torque-free (exo_impedance or exo_can_io gone) that is read from the
//    ground truth; where exo_impedance bridges with its low-gain hold (exo_trajectory or
//    exo_gait_phase gone) it is the first JointCommand in hold mode, counted in 1 kHz cycles;
//  * the largest torque the drives received from the fault until normal operation, against
//    the clamp (40 N m), and that exo_can_io never saw a non-finite command;
//  * how long after SIGCONT or the restart normal operation resumed: impedance-mode commands
//    again and, where the drives were torque-free, torque at the drives again;
//  * every service runs under the real-time audit (tests/tools/rt_audit_preload.cpp): no
//    allocation, free or lock on a real-time thread through all of it.
// One line per fault is printed; docs/reliability.md holds the figures.

#include <signal.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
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
using test::drain;
using test::Observer;
using test::Process;
using test::Rig;
using test::run_for;
using test::Seen;
using namespace std::chrono_literals;

constexpr double kClampNm = 40.0;  // deploy/config/can_io.yaml torque_limit_nm
// The drives' RPDO deadline given to exo_sim: the 3 ms (exo_sim's default is 10 ms,
// since 3 ms trips on this VM's stalls of exo_can_io). 2 ms tripped the drives even more
// often outside exo_can_io's faults, docs/reliability.md.
constexpr double kDriveRpdoTimeoutMs = 3.0;

enum class Fault { kStop50ms, kKillRestart };

// How the safe state of a service's failure is judged.
enum class SafeState {
  kHoldMode,      // exo_impedance's low-gain hold (its trajectory stopped)
  kZeroAtDrives,  // no torque at the drives: exo_can_io's gate (exo_impedance gone)
  kDrivesOff,     // no torque at the drives: the drives' own RPDO deadline (exo_can_io gone)
};

struct Target {
  const char* service;  // ServiceStatus name and config file name after "exo_"
  const char* bin;
  SafeState safe;
};

struct Phase {
  std::string service;
  Fault fault = Fault::kStop50ms;
  SafeState safe = SafeState::kHoldMode;
  std::int64_t fault_ns = 0;    // the signal was sent
  std::int64_t resume_ns = 0;   // SIGCONT sent, or the restarted process started
  std::int64_t normal_ns = -1;  // first impedance-mode command after resume_ns
  std::int64_t end_ns = 0;
  // From the observer:
  std::uint64_t last_command_seq = 0;  // the last JointCommand that arrived before the signal
  std::optional<long long> hold_after_cycles;  // hold mode: first hold seq - last trajectory seq
  // From the ground truth (filled at the end):
  double safe_ms = std::nan("");      // torque-free cases: ms to no torque at the drives
  double safe_cycles = std::nan("");  // hold: 1 kHz cycles; exo_can_io's gate: SYNCs
  double max_torque_nm = 0.0;
  double resumed_ms = std::nan("");
  std::uint64_t drive_trips = 0;  // the drives' RPDO deadline, from exo_sim's ServiceStatus
};

std::uint64_t drive_trips_of(const Seen& s) {
  if (s.status.count("exo_sim") == 0) return 0;
  return counter_of(s.status.at("exo_sim"), "drive_rpdo_timeouts").value_or(0);
}

const char* fault_name(Fault f) {
  return f == Fault::kStop50ms ? "SIGSTOP 50 ms" : "SIGKILL+restart";
}

// A service's newest ServiceStatus as text (state, message, counters), for failure messages.
std::string status_text(const Seen& s, const std::string& service) {
  const auto it = s.status.find(service);
  if (it == s.status.end()) return service + ": no ServiceStatus";
  std::string out = service + " state " + std::to_string(static_cast<int>(it->second.state())) +
                    " \"" + it->second.message().c_str() + "\"";
  for (const exo::NamedCounter& c : it->second.counters())
    out += " " + std::string(c.name().c_str()) + "=" + std::to_string(c.value());
  return out;
}

// Runs the observer until an impedance-mode command arrives after `after_ns` (and, for the
// zero-torque cases, exo_can_io is not in its safe state any more), or until the timeout.
std::int64_t wait_normal(Observer& obs, Seen& s, std::int64_t after_ns,
                         std::chrono::seconds timeout) {
  const std::int64_t until = rt::now_ns() + std::chrono::nanoseconds(timeout).count();
  while (rt::now_ns() < until) {
    run_for(obs, s, 20ms);
    std::int64_t first = -1;
    for (const auto& [seq, c] : s.commands) {
      if (c.received_ns > after_ns && c.mode == exo::MODE_IMPEDANCE &&
          (first < 0 || c.received_ns < first))
        first = c.received_ns;
    }
    if (first >= 0) return first;
  }
  return -1;
}

// EXO_STRICT_TIMING=1: the safe-state timing targets themselves are asserted (a quiet
// machine); without it, bounds that a working reaction meets on a loaded one.
bool strict_timing() {
  const char* v = std::getenv("EXO_STRICT_TIMING");
  return v != nullptr && std::string(v) == "1";
}

struct SafeBounds {
  double hold_cycles;    // exo_impedance's hold, in 1 kHz cycles after the last trajectory
  double zero_syncs;     // exo_can_io's zero torque, in SYNCs after the last command
  double drives_off_ms;  // the drives' RPDO deadline, in ms after the last SYNC
};

SafeBounds safe_bounds(bool strict) {
  if (strict) return {6.0, 3.0, kDriveRpdoTimeoutMs + 1.5};
  return {25.0, 10.0, kDriveRpdoTimeoutMs + 12.0};
}

TEST(FaultCampaign, EachRealTimeServiceStoppedKilledAndRestartedEndsSafeAndResumes) {
  Rig rig("faults", "  drive_rpdo_timeout_ms: " + std::to_string(kDriveRpdoTimeoutMs) + "\n");
  rig.audit_rt(RT_AUDIT_LIB);
  const std::vector<Target> targets = {
      {"gait_phase", EXO_GAIT_PHASE_BIN, SafeState::kHoldMode},
      {"trajectory", EXO_TRAJECTORY_BIN, SafeState::kHoldMode},
      {"impedance", EXO_IMPEDANCE_BIN, SafeState::kZeroAtDrives},
      {"can_io", EXO_CAN_IO_BIN, SafeState::kDrivesOff},
  };
  Process sim = rig.start(EXO_SIM_BIN, "sim");
  std::map<std::string, std::unique_ptr<Process>> procs;
  for (const Target& t : {targets[3], targets[0], targets[1], targets[2]}) {
    procs[t.service] = std::make_unique<Process>(rig.start(t.bin, t.service));
  }
  Observer obs(rig.domain);
  {
    Seen warm;
    ASSERT_GE(wait_normal(obs, warm, 0, 30s), 0)
        << "no JointCommand in impedance mode; exo_impedance log:\n"
        << rig.log("impedance");
    run_for(obs, warm, 3s);  // walking detected, ramps done
  }

  std::vector<Phase> phases;
  std::map<std::string, int> restarts;
  std::uint64_t invalid_commands = 0;
  // EXO_FAULT_CAMPAIGN_ONLY=<service>: only that service's faults (to look into one).
  const char* only = std::getenv("EXO_FAULT_CAMPAIGN_ONLY");
  for (const Target& t : targets) {
    if (only != nullptr && std::string(only) != t.service) continue;
    for (Fault f : {Fault::kStop50ms, Fault::kKillRestart}) {
      Phase p;
      p.service = t.service;
      p.fault = f;
      p.safe = t.safe;
      Seen s;
      run_for(obs, s, 1s);  // steady state before the fault
      const std::uint64_t seq_before = s.commands.empty() ? 0 : s.commands.rbegin()->first;
      const std::uint64_t trips_before = drive_trips_of(s);
      std::uint64_t desired_before = s.desired.empty() ? 0 : s.desired.rbegin()->first;
      Process& proc = *procs.at(t.service);
      p.fault_ns = rt::now_ns();
      if (f == Fault::kStop50ms) {
        proc.kill(SIGSTOP);
        std::this_thread::sleep_for(50ms);
        p.resume_ns = rt::now_ns();
        proc.kill(SIGCONT);
        run_for(obs, s, 200ms);
      } else {
        proc.kill(SIGKILL);
        ASSERT_TRUE(proc.wait(5s).has_value());
        run_for(obs, s, 1s);  // the outage
        const std::string log =
            std::string(t.service) + "_" + std::to_string(++restarts[t.service]);
        p.resume_ns = rt::now_ns();
        procs[t.service] = std::make_unique<Process>(rig.start(t.bin, t.service, log));
      }
      p.normal_ns = wait_normal(obs, s, p.resume_ns, 20s);
      EXPECT_GE(p.normal_ns, 0) << t.service << " " << fault_name(f)
                                << ": no impedance-mode command again within 20 s; status: "
                                << status_text(s, "exo_" + std::string(t.service)) << "; "
                                << status_text(s, "exo_impedance");
      run_for(obs, s, 1500ms);  // the drives re-armed (20 good commands) and torque again
      p.end_ns = rt::now_ns();
      p.drive_trips = drive_trips_of(s) - trips_before;

      // The last JointCommand published before the signal: those in flight arrive within a
      // few ms; a stopped exo_impedance publishes nothing for 50 ms and then answers its
      // backlog with seqs that close the gap (so the gap in seq says nothing), a killed one
      // nothing until its restart.
      p.last_command_seq = seq_before;
      for (const auto& [seq, c] : s.commands) {
        if (c.received_ns <= p.fault_ns + 20'000'000)
          p.last_command_seq = std::max(p.last_command_seq, seq);
      }
      if (t.safe == SafeState::kHoldMode) {
        // The newest trajectory published before the signal (received within 20 ms of it, as
        // the commands above), and the first hold command after it. Under load exo_trajectory
        // can answer its last GaitPhase more than 20 ms after the signal, which makes the
        // count a cycle or two larger (5-6 in a CI run); the observer takes desired samples
        // before commands in each drain, so their arrival order cannot be used instead.
        std::uint64_t last_desired = desired_before;
        for (const auto& [dseq, received] : s.desired_received) {
          if (received <= p.fault_ns + 20'000'000) last_desired = std::max(last_desired, dseq);
        }
        for (const auto& [seq, c] : s.commands) {
          if (seq <= last_desired || c.mode != exo::MODE_HOLD) continue;
          p.hold_after_cycles = static_cast<long long>(seq) - static_cast<long long>(last_desired);
          break;
        }
      }
      if (s.status.count("exo_can_io") != 0) {
        if (auto v = counter_of(s.status.at("exo_can_io"), "invalid_commands"))
          invalid_commands = std::max(invalid_commands, *v);
      }
      for (const Target& other : targets) {
        EXPECT_TRUE(procs.at(other.service)->running())
            << "exo_" << other.service << " died during the " << fault_name(f) << " of exo_"
            << t.service << "; log:\n"
            << rig.log(other.service);
      }
      phases.push_back(p);
    }
  }
  EXPECT_EQ(invalid_commands, 0u) << "exo_can_io received a non-finite command";
  Seen last;
  run_for(obs, last, 1500ms);
  ASSERT_NE(last.status.count("exo_can_io"), 0u);
  {
    // Operational at the end, judged over the last 1.5 s of status: on a loaded machine the
    // command watchdog trips now and then (each trip is 20 commands of safe state), so one
    // sample may catch it safe (under tests/tools/sched_noise the last one did, with "safe:
    // stale_command").
    const std::vector<exo::ServiceState>& st = last.states.at("exo_can_io");
    const auto active = std::count(st.begin(), st.end(), exo::STATE_ACTIVE);
    EXPECT_GE(2 * active, static_cast<std::ptrdiff_t>(st.size()))
        << "exo_can_io not operational at the end: " << active << " of " << st.size()
        << " status samples active; the last: " << last.status.at("exo_can_io").message();
  }
  const std::optional<std::uint64_t> sim_timeouts =
      last.status.count("exo_sim") != 0
          ? counter_of(last.status.at("exo_sim"), "drive_rpdo_timeouts")
          : std::nullopt;
  // A clean stop of everything: each writes its real-time audit report.
  for (auto& [name, proc] : procs) proc->kill(SIGTERM);
  for (auto& [name, proc] : procs) EXPECT_EQ(proc->wait(10s), 0) << "exo_" << name;
  sim.kill(SIGTERM);
  ASSERT_EQ(sim.wait(10s), 0);

  // The real-time audit: no allocation, free or lock on any real-time thread, through all of
  // the faults above (the restarted processes from their restart on).
  // (Not in the sanitizer build, where the tool is not built: RT_AUDIT_LIB is "".)
  if (!rig.audit_library.empty()) {
    const std::vector<test::RtAuditLine> audit = test::rt_audit_lines(rig.audit_file());
    std::printf("\n");
    for (const test::RtAuditLine& a : audit) std::printf("%s\n", a.line.c_str());
    for (const char* name :
         {"exo_sim", "exo_can_io", "exo_gait_phase", "exo_trajectory", "exo_impedance"}) {
      const auto it = std::find_if(audit.begin(), audit.end(),
                                   [&](const test::RtAuditLine& a) { return a.service == name; });
      ASSERT_NE(it, audit.end()) << name << " wrote no audit report";
      EXPECT_GT(it->audited_s, 1.0) << it->line;
      EXPECT_EQ(it->allocations, 0u) << it->line;
      EXPECT_EQ(it->frees, 0u) << it->line;
      EXPECT_EQ(it->locks, 0u) << it->line;
    }
  }

  // The ground truth: every row's torque within the clamp and finite; per phase the safe
  // state and the resumption.
  const test::GroundTruthCsv truth(rig.truth);
  ASSERT_GT(truth.rows(), 10'000u);
  const std::vector<double>& mono = truth.column("mono_ns");
  const std::vector<double>& syncs = truth.column("syncs");
  std::array<const std::vector<double>*, 4> tau{};
  static const char* kTau[] = {"tau_command_right_hip_nm", "tau_command_right_knee_nm",
                               "tau_command_left_hip_nm", "tau_command_left_knee_nm"};
  for (std::size_t j = 0; j < 4; ++j) tau[j] = &truth.column(kTau[j]);
  ASSERT_FALSE(tau[3]->empty());
  auto zero_at = [&](std::size_t i) {
    for (std::size_t j = 0; j < 4; ++j) {
      if ((*tau[j])[i] != 0.0) return false;
    }
    return true;
  };
  double max_all = 0.0;
  std::size_t non_finite = 0;
  for (std::size_t i = 0; i < truth.rows(); ++i) {
    for (std::size_t j = 0; j < 4; ++j) {
      const double v = (*tau[j])[i];
      if (!std::isfinite(v)) ++non_finite;
      max_all = std::max(max_all, std::abs(v));
    }
  }
  EXPECT_EQ(non_finite, 0u);
  EXPECT_LE(max_all, kClampNm) << "torque above the clamp at the drives";

  std::printf("\n%-11s %-16s %-28s %16s %12s %12s %12s\n", "service", "fault", "safe state",
              "safe after", "max |tau|", "resumed in", "drive trips");
  for (Phase& p : phases) {
    for (std::size_t i = 0; i < truth.rows(); ++i) {
      if (mono[i] >= static_cast<double>(p.fault_ns) && mono[i] <= static_cast<double>(p.end_ns)) {
        for (std::size_t j = 0; j < 4; ++j)
          p.max_torque_nm = std::max(p.max_torque_nm, std::abs((*tau[j])[i]));
      }
    }
    const char* what = "";
    if (p.safe == SafeState::kHoldMode) {
      what = "hold (exo_impedance)";
      if (p.hold_after_cycles) p.safe_cycles = static_cast<double>(*p.hold_after_cycles);
    } else {
      // The SYNC of the last good command: for exo_impedance the SYNC its last command was
      // computed for; for exo_can_io the last SYNC the drives got before the gap.
      std::size_t from = 0;
      double t_last = -1;
      if (p.safe == SafeState::kZeroAtDrives) {
        what = "zero torque (exo_can_io)";
        for (std::size_t i = 0; i < truth.rows(); ++i) {
          if (syncs[i] >= static_cast<double>(p.last_command_seq)) {
            from = i;
            t_last = mono[i];
            break;
          }
        }
      } else {
        what = "drives off (RPDO deadline)";
        // The last SYNC before a gap of more than 1.5 periods, from just before the signal
        // (a SYNC sent before it may reach the drives after it).
        for (std::size_t i = 0; i < truth.rows(); ++i) {
          if (mono[i] < static_cast<double>(p.fault_ns) - 5e6) continue;
          if (t_last < 0 || syncs[i] != syncs[from]) {
            from = i;
            t_last = mono[i];
          } else if (mono[i] - t_last > 1.5e6) {
            break;
          }
        }
      }
      if (t_last >= 0) {
        for (std::size_t i = from; i < truth.rows() && mono[i] < t_last + 200e6; ++i) {
          if (zero_at(i)) {
            p.safe_ms = (mono[i] - t_last) / 1e6;
            if (p.safe == SafeState::kZeroAtDrives) {
              // Counted from the last command the observer saw, and from the ground truth
              // alone: exo_can_io repeats the newest command until its watchdog, so the last
              // change of the drives' torque before the zero is the SYNC after the last
              // command (the observer can lag behind exo_can_io under load). The smaller.
              std::size_t k = i - 1;
              auto same = [&](std::size_t a, std::size_t b) {
                for (std::size_t j = 0; j < 4; ++j) {
                  if ((*tau[j])[a] != (*tau[j])[b]) return false;
                }
                return true;
              };
              while (k > from && same(k, k - 1)) --k;
              const double by_observer = syncs[i] - syncs[from];
              const double by_truth = syncs[i] - (syncs[k] - 1);
              p.safe_cycles = std::min(by_observer, by_truth);
              if (std::getenv("EXO_FAULT_CAMPAIGN_DEBUG") != nullptr)
                std::printf(
                    "%s: last command seq %llu, torque last changed at SYNC %.0f, "
                    "first zero row at SYNC %.0f\n",
                    p.service.c_str(), static_cast<unsigned long long>(p.last_command_seq),
                    syncs[k], syncs[i]);
            }
            break;
          }
        }
      }
    }
    // Normal operation again: impedance-mode commands and, where the drives were torque-free,
    // torque at the drives.
    double normal = p.normal_ns < 0 ? -1 : static_cast<double>(p.normal_ns);
    if (normal >= 0 && p.safe != SafeState::kHoldMode) {
      double torque_again = -1;
      for (std::size_t i = 0; i < truth.rows(); ++i) {
        if (mono[i] > static_cast<double>(p.resume_ns) && !zero_at(i)) {
          torque_again = mono[i];
          break;
        }
      }
      normal = torque_again < 0 ? -1 : std::max(normal, torque_again);
    }
    if (normal >= 0) p.resumed_ms = (normal - static_cast<double>(p.resume_ns)) / 1e6;
    char safe_text[32];
    if (p.safe == SafeState::kHoldMode) {
      std::snprintf(safe_text, sizeof safe_text, "%.0f cycles", p.safe_cycles);
    } else if (p.safe == SafeState::kZeroAtDrives) {
      std::snprintf(safe_text, sizeof safe_text, "%.0f SYNCs", p.safe_cycles);
    } else {
      std::snprintf(safe_text, sizeof safe_text, "%.1f ms", p.safe_ms);
    }
    std::printf("%-11s %-16s %-28s %16s %9.2f Nm %9.0f ms %12llu\n", p.service.c_str(),
                fault_name(p.fault), what, safe_text, p.max_torque_nm, p.resumed_ms,
                static_cast<unsigned long long>(p.drive_trips));

    const std::string label = p.service + " " + fault_name(p.fault);
    EXPECT_LE(p.max_torque_nm, kClampNm) << label;
    ASSERT_FALSE(std::isnan(p.safe == SafeState::kDrivesOff ? p.safe_ms : p.safe_cycles))
        << label << ": the safe state was never applied";
    // The targets (strict) and what tells a working reaction from a broken one on a loaded
    // machine (default). Under load the judges are late too: the simulated drives' deadline
    // check runs in exo_sim and the observer counts cycles from what it receives. Under
    // tests/tools/sched_noise (bursts of 1-6 ms on both CPUs) a gait_phase kill was counted
    // as a hold after 12 cycles and a stopped exo_can_io as drives off after 7 ms, while
    // exo_impedance's own hold rule and the drives' 3 ms deadline were unchanged. A reaction
    // that is missing shows as the 50 ms of the stop or more (or never), which both catch.
    // The figures are printed above either way; docs/reliability.md has them from a quiet run
    // with EXO_STRICT_TIMING=1.
    const SafeBounds b = safe_bounds(strict_timing());
    switch (p.safe) {
      case SafeState::kHoldMode:
        // exo_impedance bridges 3 cycles with the newest trajectory, then holds: 4, counted
        // by the observer as up to 6 on a quiet machine (the 20 ms window above).
        EXPECT_LE(p.safe_cycles, b.hold_cycles) << label;
        break;
      case SafeState::kZeroAtDrives:
        // command_timeout_cycles 2: zero at SYNC n+3 after the command for SYNC n (in SYNCs:
        // the ground truth's 1 ms rows put up to a ms on the time).
        EXPECT_LE(p.safe_cycles, b.zero_syncs) << label;
        break;
      case SafeState::kDrivesOff:
        // The deadline, plus the simulated drive's 1 ms check period.
        EXPECT_LE(p.safe_ms, b.drives_off_ms) << label;
        break;
    }
    EXPECT_FALSE(std::isnan(p.resumed_ms)) << label << ": normal operation did not resume";
    EXPECT_LT(p.resumed_ms, 15'000.0) << label;
  }
  // The drives' RPDO deadline: it must trip when exo_can_io is gone (all four drives). It also
  // trips whenever exo_can_io's own cycle is late by more than the deadline: on this 2-core VM
  // that happens during the restarts (a new process's mlockall and participant) and, late in a
  // CI run, in the other phases too (CI, session 7: 92 drive trips in a 35 s run, 23 events of
  // all four drives; 0-20 in runs on a quiet machine). Each is some tens of ms without torque:
  // printed, and bounded only against a deadline that trips on every cycle it is armed (that
  // gives thousands), as exo_can_io's own watchdog is in test_loop_processes.
  std::uint64_t other_trips = 0;
  for (const Phase& p : phases) {
    const std::string label = p.service + " " + fault_name(p.fault);
    if (p.safe == SafeState::kDrivesOff) {
      EXPECT_GE(p.drive_trips, 4u) << label << ": the drives did not all trip their deadline";
    } else {
      other_trips += p.drive_trips;
    }
  }
  std::printf(
      "drives' RPDO deadline (%.0f ms) tripped %llu times in all (each drive counted), "
      "%llu of them outside exo_can_io's faults\n",
      kDriveRpdoTimeoutMs, static_cast<unsigned long long>(sim_timeouts.value_or(0)),
      static_cast<unsigned long long>(other_trips));
  EXPECT_LE(other_trips, 400u) << "the drives' RPDO deadline trips in normal operation";
}

}  // namespace
}  // namespace exo
