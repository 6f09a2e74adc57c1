// The real-time chain of the five processes as function calls in one process, no DDS: the
// baseline that bench_loop_latency.sh compares the distributed loop with.
//
// Per 1 kHz cycle of the simulated exoskeleton (sim::Simulator, the plant of exo_sim):
//   sensors -> gait::PhaseEstimator (exo_gait_phase) -> motion::TrajectoryGenerator
//   (exo_trajectory, start-up policy as the service chooses it) -> control::Controller
//   (exo_impedance) -> torque back into the simulator.
// The time of the chain (sensors ready to torque ready) is recorded per cycle; the plant's own
// step is not. Configuration: the deployed files (deploy/config/*.yaml).
//
//   bench_loop_inprocess [--seconds S]   (simulated seconds, default 60; runs faster than real
//                                         time, one cycle after the other)

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "config/config.hpp"
#include "control/control_config.hpp"
#include "control/controller.hpp"
#include "gait/phase_estimator.hpp"
#include "motion/generator.hpp"
#include "rt/clock.hpp"
#include "rt/latency_histogram.hpp"
#include "sim/sim_config.hpp"
#include "sim/simulator.hpp"
#include "trajectory_service.hpp"

using namespace exo;

int main(int argc, char** argv) {
  double seconds = 60.0;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--seconds") == 0 && i + 1 < argc) {
      seconds = std::atof(argv[++i]);
    } else {
      std::printf("usage: bench_loop_inprocess [--seconds S]\n");
      return std::strcmp(argv[i], "--help") == 0 ? 0 : 2;
    }
  }
  if (!(seconds > 0.0)) {
    std::fprintf(stderr, "bench_loop_inprocess: --seconds must be > 0\n");
    return 2;
  }
  const std::string cfg = std::string(EXO_SOURCE_DIR) + "/deploy/config/";
  config::Document physics = config::Document::load_file(cfg + "sim_physics.yaml");
  sim::SimConfig sim_config = sim::SimConfig::from_config(physics.root());
  sim_config.profile = sim::GaitProfile::load(EXO_SOURCE_DIR "/deploy/profiles/flat_walking.yaml");
  sim::Simulator plant(sim_config);

  config::Document gait_doc = config::Document::load_file(cfg + "gait_phase.yaml");
  gait::PhaseEstimator estimator(
      gait::PhaseEstimatorConfig::from_config(gait_doc.root().child("gait_phase")));

  config::Document traj_doc = config::Document::load_file(cfg + "trajectory.yaml");
  trajectory::TrajectoryConfig traj_config =
      trajectory::TrajectoryConfig::from_config(traj_doc.root(), {});
  traj_config.policy_dir.clear();  // the default policy, never a pilot's file
  const trajectory::StartPolicy start = trajectory::choose_start_policy(traj_config, "");
  motion::TrajectoryGenerator generator(traj_config.motion, start.policy);

  config::Document imp_doc = config::Document::load_file(cfg + "impedance.yaml");
  control::Controller controller(
      control::ControlConfig::from_config(imp_doc.root().child("control")));

  constexpr double kDt = 0.001;
  const auto cycles = static_cast<std::uint64_t>(seconds / kDt);
  rt::LatencyHistogram chain;
  JointVector q_prev = plant.sensors().q_rad;
  double sq_err = 0.0;
  std::uint64_t err_n = 0;
  bool started = false;
  controller.request_mode(controller.config().controller);
  for (std::uint64_t k = 1; k <= cycles; ++k) {
    plant.step(kDt);
    const sim::SensorOutputs& s = plant.sensors();
    const auto stamp = static_cast<std::int64_t>(k) * 1'000'000;

    const std::int64_t t0 = rt::now_ns();
    gait::GaitInput in;
    in.stamp_ns = stamp;
    in.heel_contact = s.heel_contact;
    in.toe_contact = s.toe_contact;
    const gait::GaitOutput& g = estimator.update(in);
    motion::GaitSample gs;
    gs.seq = k;
    gs.source_stamp_ns = stamp;
    gs.phase_rad = g.phase_rad;
    gs.omega_rad_s = g.omega_rad_s;
    gs.amplitude = g.amplitude;
    gs.heel_strike_mask = g.heel_strike_mask;
    gs.state = static_cast<motion::GaitState>(static_cast<std::uint8_t>(g.state));
    motion::MeasuredSample m;
    m.q_rad = s.q_rad;
    m.q_intent_rad = s.q_rad;  // exo_gait_phase's fallback intent
    m.cuff_force_n = s.cuff_force_n;
    control::MeasuredState x;
    x.q_rad = s.q_rad;
    x.qd_rad_s = (s.q_rad - q_prev) / kDt;  // exo_can_io differentiates positions too
    if (!started) {
      generator.reset(x.q_rad, x.qd_rad_s);
      started = true;
    }
    const motion::DesiredSample d = generator.update(gs, m);
    control::ImpedanceReference ref;
    ref.q_d_rad = d.q_d_rad;
    ref.qd_d_rad_s = d.qd_d_rad_s;
    ref.qdd_d_rad_s2 = d.qdd_d_rad_s2;
    ref.kp_nm_rad = d.kp_nm_per_rad;
    ref.kd_nms_rad = d.kd_nm_s_per_rad;
    const control::ControlCommand& c = controller.update(x, ref, kDt);
    chain.record(rt::now_ns() - t0);

    plant.set_torque_command(c.torque_nm);
    q_prev = s.q_rad;
    if (plant.time_s() > 5.0) {
      sq_err += (plant.truth().exo_q_rad - plant.truth().pilot_intended_q_rad).squaredNorm();
      ++err_n;
    }
  }
  std::printf(
      "in-process chain (estimator + generator + controller), %llu cycles: p50 %.2f us, p99 "
      "%.2f us, p99.9 %.2f us, max %.2f us\n",
      static_cast<unsigned long long>(chain.count()),
      static_cast<double>(chain.quantile_ns(0.5)) / 1e3,
      static_cast<double>(chain.quantile_ns(0.99)) / 1e3,
      static_cast<double>(chain.quantile_ns(0.999)) / 1e3,
      static_cast<double>(chain.max_ns()) / 1e3);
  std::printf(
      "RESULT inprocess_p50_us=%.3f inprocess_p99_us=%.3f inprocess_p999_us=%.3f "
      "inprocess_max_us=%.3f tracking_rms_rad=%.4f\n",
      static_cast<double>(chain.quantile_ns(0.5)) / 1e3,
      static_cast<double>(chain.quantile_ns(0.99)) / 1e3,
      static_cast<double>(chain.quantile_ns(0.999)) / 1e3,
      static_cast<double>(chain.max_ns()) / 1e3,
      err_n > 0 ? std::sqrt(sq_err / (4.0 * static_cast<double>(err_n))) : 0.0);
  return 0;
}
