#pragma once
/// The distributed mode of a scenario: the same YAML drives the real processes. The services'
/// configuration files are written from the deployed ones (deploy/config) with the scenario's
/// settings (profile, controller and its model, learner algorithm, lambda, seed, rollouts,
/// joints, goal learning), then deploy/demo.sh runs them: the five real-time services over
/// shared-memory DDS in real time, exo_learner learning online, exo_monitor recording, and a
/// summary against the simulator's ground truth. One (algorithm, lambda, seed): the first of
/// the scenario's lists (a real-time run takes minutes, not seconds).

#include <string>

#include "run.hpp"
#include "scenario.hpp"

namespace exo::experiment {

/// Writes sim.yaml, can_io.yaml, gait_phase.yaml, trajectory.yaml, impedance.yaml and
/// learner.yaml into `config_dir` (created), from the files in `deployed_dir` (sim, can_io,
/// frame map) and the scenario's own files; the run's outputs (ground truth, learner progress
/// and checkpoint) go to `out_dir`. Throws std::runtime_error on a file it cannot read or write
/// and std::invalid_argument on a scenario the distributed system cannot run (phase_source:
/// truth: exo_gait_phase estimates the phase from the foot switches).
void write_service_configs(const Scenario& scenario, const RunSpec& spec,
                           const std::string& deployed_dir, const std::string& config_dir,
                           const std::string& out_dir);

/// The learning loops of the scenario as learner updates: one per learned leg and loop.
std::size_t distributed_updates(const Scenario& scenario);

}  // namespace exo::experiment
