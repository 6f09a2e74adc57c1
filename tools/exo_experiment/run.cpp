#include "run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>

#include "rollout_planner.hpp"

namespace exo::experiment {

namespace {

// Policy id of an evaluation: never one the planner issues (it counts up from 1).
constexpr std::uint32_t kEvaluationPolicyId = 0x7fffffffU;

double median_of(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

learning::GaitCycle to_gait_cycle(const motion::CycleData& c) {
  learning::GaitCycle g;
  g.leg = c.leg;
  g.points.resize(static_cast<std::size_t>(std::max(c.point_count, 0)));
  for (std::size_t i = 0; i < g.points.size(); ++i) {
    const motion::CyclePoint& p = c.points[i];
    learning::GaitPoint& q = g.points[i];
    q.phase_rad = p.phase_rad;
    q.q_rad = p.q_rad;
    q.q_d_rad = p.q_d_rad;
    q.q_intent_rad = p.q_intent_rad;
    q.force_n = p.cuff_force_n;
    q.kp_nm_per_rad = p.kp_nm_per_rad;
    q.qdd_d_rad_s2 = p.qdd_d_rad_s2;
  }
  return g;
}

Evaluation evaluate(const World& world, const motion::Policy& policy, std::uint8_t legs,
                    std::size_t cycles,
                    const std::function<double(std::size_t, const learning::GaitCycle&)>& cost_of,
                    GainSchedule* gains) {
  auto copy = std::make_unique<World>(world);  // large: on the heap
  motion::Policy p = policy;
  p.policy_id = kEvaluationPolicyId;
  p.rollout_id = 0;
  const motion::PolicyCheck check = copy->offer(p);
  if (!check.ok()) throw std::invalid_argument("evaluated policy refused: " + to_string(check));
  Evaluation e;
  std::array<std::size_t, kLegs> done{};
  std::array<double, kLegs> cost_sum{};
  std::array<double, kJoints> kp_sum{};
  std::array<std::size_t, kJoints> kp_n{};
  // Room for the policy to take effect at the next heel strike plus the cycles, at the
  // recorder's longest accepted cycle; a World that does not walk fails instead of hanging.
  const double limit_s = copy->time_s() + static_cast<double>(cycles + 2) *
                                              world.generator().config().recorder.max_cycle_s * 3.0;
  auto pending = [&] {
    for (std::size_t leg = 0; leg < kLegs; ++leg) {
      if ((legs & (1U << leg)) != 0 && done[leg] < cycles) return true;
    }
    return false;
  };
  while (pending()) {
    if (copy->time_s() > limit_s) {
      throw std::runtime_error("evaluation: no complete cycle of the evaluated policy within " +
                               std::to_string(limit_s - world.time_s()) + " s");
    }
    const std::uint8_t mask = copy->step();
    for (std::size_t leg = 0; leg < kLegs; ++leg) {
      if ((mask & (1U << leg)) == 0 || (legs & (1U << leg)) == 0 || done[leg] >= cycles) continue;
      const motion::CycleData& c = copy->completed_cycle(static_cast<Leg>(leg));
      if (c.policy_id != kEvaluationPolicyId) continue;  // the cycle that was running before
      const learning::GaitCycle g = to_gait_cycle(c);
      cost_sum[leg] += cost_of(leg, g);
      const LegCycleMetrics& m = copy->closed_metrics(static_cast<Leg>(leg));
      e.force_rms_n[leg] += m.force_rms_n();
      e.force_peak_n[leg] = std::max(e.force_peak_n[leg], m.force_peak_n);
      e.hip_range_rad[leg] += m.hip_range_rad();
      for (std::size_t i = 0; i < 2; ++i) e.tracking_rms_rad[2 * leg + i] += m.tracking_rms_rad(i);
      for (const learning::GaitPoint& pt : g.points) {
        for (std::size_t i = 0; i < 2; ++i) {
          kp_sum[2 * leg + i] += pt.kp_nm_per_rad[static_cast<Eigen::Index>(2 * leg + i)];
          ++kp_n[2 * leg + i];
        }
      }
      if (gains != nullptr && done[leg] == 0) {
        // The resampled points start at the heel strike, whose wrapped phase may be just below
        // 2 pi: sorted by phase, so that a plot over [0, 2 pi) has no return stroke.
        std::vector<const learning::GaitPoint*> sorted;
        for (const learning::GaitPoint& pt : g.points) sorted.push_back(&pt);
        std::sort(sorted.begin(), sorted.end(),
                  [](const auto* a, const auto* b) { return a->phase_rad < b->phase_rad; });
        for (std::size_t i = 0; i < 2; ++i) {
          const std::size_t j = 2 * leg + i;
          gains->phase_rad[j].clear();
          gains->kp_nm_per_rad[j].clear();
          for (const learning::GaitPoint* pt : sorted) {
            gains->phase_rad[j].push_back(pt->phase_rad);
            gains->kp_nm_per_rad[j].push_back(pt->kp_nm_per_rad[static_cast<Eigen::Index>(j)]);
          }
        }
      }
      ++done[leg];
    }
  }
  e.cycles = cycles;
  const auto n = static_cast<double>(cycles);
  for (std::size_t leg = 0; leg < kLegs; ++leg) {
    if ((legs & (1U << leg)) == 0) continue;
    e.cost += cost_sum[leg] / n;
    e.force_rms_n[leg] /= n;
    e.hip_range_rad[leg] /= n;
    for (std::size_t i = 0; i < 2; ++i) e.tracking_rms_rad[2 * leg + i] /= n;
  }
  for (std::size_t j = 0; j < kJoints; ++j) {
    e.mean_kp_nm_per_rad[j] = kp_n[j] == 0 ? 0.0 : kp_sum[j] / static_cast<double>(kp_n[j]);
  }
  return e;
}

std::optional<std::size_t> convergence_update(const std::vector<CurveRow>& curve, double band) {
  if (curve.empty()) return std::nullopt;
  std::vector<double> tail;
  for (std::size_t i = curve.size() >= 5 ? curve.size() - 5 : 0; i < curve.size(); ++i) {
    tail.push_back(curve[i].mean.cost);
  }
  const double final_cost = median_of(tail);
  const double tolerance = band * std::abs(final_cost);
  std::optional<std::size_t> from;
  for (std::size_t i = curve.size(); i-- > 0;) {
    if (std::abs(curve[i].mean.cost - final_cost) > tolerance) break;
    from = curve[i].update;
  }
  return from;
}

Evaluation evaluate_controller(const Scenario& scenario, control::ControlMode mode,
                               std::uint64_t seed) {
  WorldConfig wc = scenario.world;
  wc.sim.seed = seed;
  wc.control.controller = mode;
  auto world = std::make_unique<World>(wc, scenario.start_policy);
  while (world->time_s() < scenario.warmup_s) (void)world->step();
  return evaluate(*world, scenario.start_policy, 0x3, scenario.eval_cycles,
                  [](std::size_t, const learning::GaitCycle&) { return 0.0; });
}

RunResult run_learning(const Scenario& scenario, const RunSpec& spec, const std::atomic<bool>& stop,
                       const Progress& progress) {
  const auto wall0 = std::chrono::steady_clock::now();
  RunResult r;
  r.spec = spec;
  WorldConfig wc = scenario.world;
  wc.sim.seed = spec.seed;
  auto world = std::make_unique<World>(wc, scenario.start_policy);

  learner::LearnerServiceConfig lc = scenario.learner;
  lc.learning.shape_gain.algorithm = spec.algorithm;
  lc.learning.sigma = std::sqrt(spec.lambda);  // covariance lambda x the configured exploration
  lc.learning.seed = spec.seed;
  learner::RolloutPlanner planner(lc);

  std::uint8_t learned = 0;
  for (std::size_t leg = 0; leg < kLegs; ++leg) {
    if (planner.leg_learner(leg) != nullptr)
      learned = static_cast<std::uint8_t>(learned | (1U << leg));
  }
  if (learned == 0) throw std::invalid_argument("no joint is learned (experiment.joints)");
  const auto cost_of = [&planner](std::size_t leg, const learning::GaitCycle& g) {
    const learning::PolicyLearner& l = *planner.leg_learner(leg);
    return l.cost().evaluate(g, l.mean_policy().theta).total_cost;
  };
  const double base_std = lc.learning.shape_exploration_rad;

  while (world->time_s() < scenario.warmup_s) (void)world->step();
  CurveRow row0;
  row0.sim_time_s = world->time_s();
  row0.mean = evaluate(*world, planner.mean_policy(), learned, scenario.eval_cycles, cost_of,
                       &r.initial_gains);
  row0.batch_cost = row0.best_cost = std::numeric_limits<double>::quiet_NaN();
  row0.sigma = lc.learning.sigma;
  row0.exploration = spec.lambda;
  r.curve.push_back(row0);
  if (progress) progress(spec, 0, scenario.updates);

  const std::optional<motion::Policy> first = planner.start();
  if (!first) throw std::runtime_error("the planner refused its first policy");
  if (!world->offer(*first).ok())
    throw std::runtime_error("the generator refused the first policy");

  // Each update takes about K + 2 cycles of its leg; a run far beyond that is not learning.
  const std::size_t k =
      std::max<std::size_t>(lc.learning.shape_gain.options.rollouts_per_update, 10);
  const double limit_s =
      world->time_s() + 60.0 +
      static_cast<double>(scenario.updates * (k + 3)) * scenario.world.motion.recorder.max_cycle_s;
  std::array<std::size_t, kLegs> leg_updates{};
  std::array<learner::UpdateSummary, kLegs> last{};
  std::size_t rows_done = 0;
  auto all_legs_done = [&](std::size_t n) {
    for (std::size_t leg = 0; leg < kLegs; ++leg) {
      if ((learned & (1U << leg)) != 0 && leg_updates[leg] < n) return false;
    }
    return true;
  };
  while (rows_done < scenario.updates) {
    if (stop.load(std::memory_order_relaxed)) {
      r.interrupted = true;
      break;
    }
    if (world->time_s() > limit_s) {
      throw std::runtime_error("run made " + std::to_string(rows_done) + " of " +
                               std::to_string(scenario.updates) + " updates in " +
                               std::to_string(world->time_s()) + " simulated s: cycles lost?");
    }
    const std::uint8_t mask = world->step();
    for (std::size_t leg = 0; leg < kLegs; ++leg) {
      if ((mask & (1U << leg)) == 0) continue;
      const motion::CycleData& c = world->completed_cycle(static_cast<Leg>(leg));
      learner::RecordInput in;
      in.policy_id = c.policy_id;
      in.rollout_id = c.rollout_id;
      in.leg = c.leg;
      in.cycle = to_gait_cycle(c);
      const learner::RecordOutcome out = planner.on_record(in);
      if (out.policy && !world->offer(*out.policy).ok()) {
        throw std::runtime_error("the generator refused a policy the planner validated");
      }
      if (out.update) {
        leg_updates[out.update->leg] = out.update->leg_update;
        last[out.update->leg] = *out.update;
      }
    }
    // A learning loop is done when every learned leg has made its next update.
    if (all_legs_done(rows_done + 1)) {
      ++rows_done;
      CurveRow row;
      row.update = rows_done;
      row.sim_time_s = world->time_s();
      const bool final_row = rows_done == scenario.updates;
      row.mean = evaluate(*world, planner.mean_policy(), learned, scenario.eval_cycles, cost_of,
                          final_row ? &r.final_gains : nullptr);
      double n = 0.0;
      row.batch_cost = row.best_cost = row.sigma = row.exploration = 0.0;
      for (std::size_t leg = 0; leg < kLegs; ++leg) {
        if ((learned & (1U << leg)) == 0) continue;
        row.batch_cost += last[leg].batch_cost;
        row.best_cost += last[leg].best_cost;
        row.sigma += last[leg].sigma;
        const double ratio = last[leg].exploration_shape_rad / base_std;
        row.exploration += ratio * ratio;
        n += 1.0;
      }
      row.sigma /= n;
      row.exploration /= n;
      r.curve.push_back(row);
      if (progress) progress(spec, rows_done, scenario.updates);
    }
  }
  const learner::PlannerCounters& pc = planner.counters();
  r.records_discarded = pc.unknown_policy + pc.rollout_mismatch + pc.stale + pc.bad_cycles;
  if (const auto u = convergence_update(r.curve, scenario.convergence_band)) {
    r.converged = true;
    r.converged_at = *u;
  }
  r.sim_s = world->time_s();
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return r;
}

}  // namespace exo::experiment
