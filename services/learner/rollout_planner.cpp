#include "rollout_planner.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <utility>

#include "motion/basis.hpp"

namespace exo::learner {

namespace {

JointVector goals_of(const motion::Policy& p) {
  JointVector g;
  for (std::size_t j = 0; j < kJoints; ++j) g[static_cast<Eigen::Index>(j)] = p.joints[j].goal_rad;
  return g;
}

constexpr std::uint64_t kLegSeedStride = 0x9E3779B97F4A7C15ULL;

// Adjusts the noise so that the mean the trajectory service reconstructs (weights - noise) is
// inside [lo, hi] exactly, also after rounding: the learner's mean is inside the box, but
// theta - (theta - mean) need not give the same bits back.
double mean_safe_noise(double weight, double noise, double lo, double hi) {
  const double mean = weight - noise;
  if (mean >= lo && mean <= hi) return noise;
  return weight - std::clamp(mean, lo, hi);
}

// Number of policy ids allowed before wrapping would reuse one (ids are 32 bit on the topic).
std::uint32_t next_id(std::uint32_t& counter) {
  const std::uint32_t id = counter;
  counter = counter == UINT32_MAX ? 1 : counter + 1;
  return id;
}

// A cycle as exo_trajectory's recorder makes it: its resampled number of points, every value
// finite. Anything else would be costed from garbage (a non-finite q off the via points, a NaN
// phase, fewer points than the activations assume still give a finite cost).
bool well_formed(const learning::GaitCycle& cycle, int points) {
  if (cycle.points.size() != static_cast<std::size_t>(points)) return false;
  return std::all_of(cycle.points.begin(), cycle.points.end(), [](const learning::GaitPoint& p) {
    return std::isfinite(p.phase_rad) && p.q_rad.allFinite() && p.q_d_rad.allFinite() &&
           p.q_intent_rad.allFinite() && p.force_n.allFinite() && p.kp_nm_per_rad.allFinite() &&
           p.qdd_d_rad_s2.allFinite();
  });
}

}  // namespace

const char* verdict_name(RecordVerdict v) {
  switch (v) {
    case RecordVerdict::kAccepted:
      return "accepted";
    case RecordVerdict::kUpdated:
      return "updated";
    case RecordVerdict::kMeanCycle:
      return "mean_cycle";
    case RecordVerdict::kUnknownPolicy:
      return "unknown_policy";
    case RecordVerdict::kRolloutMismatch:
      return "rollout_mismatch";
    case RecordVerdict::kStale:
      return "stale";
    case RecordVerdict::kBadCycle:
      return "bad_cycle";
  }
  return "?";
}

learning::PolicyActivations nominal_activations(const motion::MotionConfig& motion,
                                                const learning::PolicyLayout& layout) {
  learning::PolicyActivations a;
  const motion::VonMisesBasis shape = motion.shape_basis.make();
  const motion::VonMisesBasis gain = motion.gain_basis.make();
  const int points = motion.recorder.points;
  motion::BasisVector psi;
  for (std::size_t j = 0; j < kJoints; ++j) {
    if (!layout.learned[j]) continue;
    a.shape[j].resize(points, shape.size());
    a.gain[j].resize(points, gain.size());
    for (int i = 0; i < points; ++i) {
      const double phase =
          2.0 * std::numbers::pi * static_cast<double>(i) / static_cast<double>(points - 1);
      shape.activations(phase, psi);
      a.shape[j].row(i) = psi.transpose();
      gain.activations(phase, psi);
      a.gain[j].row(i) = psi.transpose();
    }
  }
  return a;
}

learning::PolicyLearnerConfig RolloutPlanner::leg_config(const learning::PolicyLearnerConfig& all,
                                                         std::size_t leg) {
  learning::PolicyLearnerConfig c = all;
  for (std::size_t j = 0; j < kJoints; ++j) {
    c.layout.learned[j] = all.layout.learned[j] && static_cast<std::size_t>(leg_of(j)) == leg;
  }
  c.seed = all.seed + kLegSeedStride * static_cast<std::uint64_t>(leg);
  return c;
}

RolloutPlanner::RolloutPlanner(const LearnerServiceConfig& config)
    : config_(config), validator_(config.motion) {
  init_legs(nullptr);
}

RolloutPlanner::RolloutPlanner(const LearnerServiceConfig& config, PlannerState state)
    : config_(config),
      validator_(config.motion),
      next_policy_id_(state.next_policy_id == 0 ? 1 : state.next_policy_id),
      next_rollout_id_(state.next_rollout_id == 0 ? 1 : state.next_rollout_id),
      counters_(state.counters) {
  init_legs(&state.legs);
}

void RolloutPlanner::init_legs(
    const std::array<std::optional<learning::LearningState>, kLegs>* states) {
  config_.motion.validate();
  for (std::size_t leg = 0; leg < kLegs; ++leg) {
    const learning::PolicyLearnerConfig c = leg_config(config_.learning, leg);
    const bool learned = c.layout.learned_count() > 0;
    if (states != nullptr && learned != (*states)[leg].has_value()) {
      throw std::invalid_argument("checkpoint and configuration disagree on whether the " +
                                  std::string(kLegNames[leg]) + " leg is learned");
    }
    if (!learned) continue;
    learning::PolicyInit init;
    for (std::size_t j = 0; j < kJoints; ++j) {
      init.shape_weights[j] = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(c.layout.n_shape()));
      if (config_.start_policy) {
        const motion::BasisVector& w = config_.start_policy->joints[j].shape_weights;
        if (w.size() != static_cast<Eigen::Index>(c.layout.n_shape())) {
          throw std::invalid_argument("the start policy's shape weights of " +
                                      std::string(kJointNames[j]) +
                                      " do not match the motion configuration");
        }
        for (Eigen::Index k = 0; k < w.size(); ++k) init.shape_weights[j][k] = w[k];
      }
    }
    init.goal_rad =
        config_.start_policy ? goals_of(*config_.start_policy) : config_.initial_goal_rad;
    std::optional<learning::PolicyActivations> act;
    if (config_.time_structure) act = nominal_activations(config_.motion, c.layout);
    if (states != nullptr) {
      legs_[leg].learner.emplace(c, init, act, *(*states)[leg]);
    } else {
      legs_[leg].learner.emplace(c, init, act);
    }
    legs_[leg].slot.proposal = legs_[leg].learner->mean_policy();
  }
}

std::uint64_t RolloutPlanner::updates() const {
  std::uint64_t n = 0;
  for (const Leg& l : legs_) n += l.learner ? l.learner->shape_gain().updates() : 0;
  return n;
}

const learning::PolicyLearner* RolloutPlanner::leg_learner(std::size_t leg) const {
  return leg < kLegs && legs_[leg].learner ? &*legs_[leg].learner : nullptr;
}

PlannerState RolloutPlanner::state() const {
  PlannerState s;
  for (std::size_t leg = 0; leg < kLegs; ++leg) {
    if (legs_[leg].learner) s.legs[leg] = legs_[leg].learner->state();
  }
  s.next_policy_id = next_policy_id_;
  s.next_rollout_id = next_rollout_id_;
  s.counters = counters_;
  return s;
}

void RolloutPlanner::advance(std::size_t leg) {
  Leg& l = legs_[leg];
  if (!l.learner) return;
  if (!config_.explore) {
    l.slot = Slot{};
    l.slot.proposal = l.learner->mean_policy();
    return;
  }
  std::erase_if(l.waiting, [&](const Waiting& w) {
    if (l.learner->shape_gain().outstanding_theta(w.proposal_id) == nullptr) return true;
    if (l.records - w.leg_records_at_send <= config_.lost_after_cycles) return false;
    if (l.learner->withdraw(w.proposal_id)) counters_.lost += 1;
    return true;
  });
  std::optional<learning::PolicyProposal> p = l.learner->propose();
  l.slot = Slot{};
  if (p) {
    l.slot.proposal_id = p->id;
    l.slot.goal_id = p->goal_id;
    l.slot.mean_rollout = !p->exploring;
    l.slot.proposal = std::move(*p);
    l.waiting.push_back(Waiting{l.slot.proposal_id, l.records});
  } else {
    // Every rollout of the batch is out: the leg runs the mean until the batch is complete.
    l.slot.proposal = l.learner->mean_policy();
  }
}

void RolloutPlanner::fill_joint(std::size_t joint, const learning::PolicyProposal& p,
                                bool exploring, motion::JointPolicy& out) const {
  // Offsets in the leg learner's own theta (only its leg's joints).
  const learning::PolicyLayout& layout =
      legs_[static_cast<std::size_t>(leg_of(joint))].learner->config().layout;
  const auto ns = static_cast<Eigen::Index>(layout.n_shape());
  const auto ng = static_cast<Eigen::Index>(layout.n_gain());
  const auto jj = static_cast<Eigen::Index>(joint);
  const Eigen::Index so = layout.shape_offset(joint);
  const Eigen::Index go = layout.gain_offset(joint);
  const double smax = config_.motion.bounds.shape_weight_max_abs;
  const double kmin = config_.motion.gains.kp_min_nm_per_rad;
  const double kmax = config_.motion.gains.kp_max_nm_per_rad;
  const double gmin = config_.motion.bounds.goal_min_rad[jj];
  const double gmax = config_.motion.bounds.goal_max_rad[jj];
  out.shape_weights = p.theta.segment(so, ns);
  out.gain_weights = p.theta.segment(go, ng);
  out.goal_rad = p.goal_rad[jj];
  if (!exploring) {
    out.shape_noise.resize(0);
    out.gain_noise.resize(0);
    out.goal_noise_rad = 0.0;
    return;
  }
  out.shape_noise.resize(ns);
  out.gain_noise.resize(ng);
  for (Eigen::Index k = 0; k < ns; ++k) {
    out.shape_noise[k] = mean_safe_noise(out.shape_weights[k], p.noise[so + k], -smax, smax);
  }
  for (Eigen::Index k = 0; k < ng; ++k) {
    out.gain_noise[k] = mean_safe_noise(out.gain_weights[k], p.noise[go + k], kmin, kmax);
  }
  out.goal_noise_rad = mean_safe_noise(out.goal_rad, p.goal_noise_rad[jj], gmin, gmax);
}

motion::Policy RolloutPlanner::base_policy() const {
  if (config_.start_policy) {
    motion::Policy p = *config_.start_policy;
    p.exploring = false;
    p.policy_id = 0;
    p.rollout_id = 0;
    for (motion::JointPolicy& j : p.joints) {
      j.shape_noise.resize(0);
      j.gain_noise.resize(0);
      j.goal_noise_rad = 0.0;
    }
    return p;
  }
  return motion::flat_policy(config_.motion, config_.initial_goal_rad);
}

motion::Policy RolloutPlanner::build(bool exploring) const {
  motion::Policy policy = base_policy();
  policy.exploring = exploring;
  for (std::size_t j = 0; j < kJoints; ++j) {
    const Leg& l = legs_[static_cast<std::size_t>(leg_of(j))];
    motion::JointPolicy& jp = policy.joints[j];
    if (l.learner && config_.learning.layout.learned[j]) {
      fill_joint(j, l.slot.proposal, exploring, jp);
    } else if (exploring) {
      jp.shape_noise = motion::BasisVector::Zero(jp.shape_weights.size());
      jp.gain_noise = motion::BasisVector::Zero(jp.gain_weights.size());
    }
  }
  return policy;
}

motion::Policy RolloutPlanner::mean_policy() const {
  motion::Policy policy = base_policy();
  for (std::size_t j = 0; j < kJoints; ++j) {
    const Leg& l = legs_[static_cast<std::size_t>(leg_of(j))];
    if (l.learner && config_.learning.layout.learned[j]) {
      fill_joint(j, l.learner->mean_policy(), false, policy.joints[j]);
    }
  }
  policy.update_count = static_cast<std::uint32_t>(std::min<std::uint64_t>(updates(), UINT32_MAX));
  return policy;
}

std::optional<motion::Policy> RolloutPlanner::publish() {
  bool exploring = false;
  for (const Leg& l : legs_) exploring = exploring || l.slot.proposal_id != 0;
  motion::Policy policy = build(exploring);
  if (!validator_.check(policy).ok()) {
    // Should never happen (every proposal is inside the same box); never send it anyway.
    counters_.policies_refused += 1;
    for (Leg& l : legs_) {
      if (l.learner && l.slot.proposal_id != 0) (void)l.learner->withdraw(l.slot.proposal_id);
      l.slot = Slot{};
      if (l.learner) l.slot.proposal = l.learner->mean_policy();
    }
    exploring = false;
    policy = build(false);
    if (!validator_.check(policy).ok()) {
      counters_.policies_refused += 1;
      return std::nullopt;
    }
  }
  policy.policy_id = next_id(next_policy_id_);
  policy.rollout_id = exploring ? next_id(next_rollout_id_) : 0;
  policy.update_count = static_cast<std::uint32_t>(std::min<std::uint64_t>(updates(), UINT32_MAX));
  Sent sent;
  sent.policy_id = policy.policy_id;
  sent.rollout_id = policy.rollout_id;
  for (std::size_t leg = 0; leg < kLegs; ++leg) {
    sent.legs[leg].proposal_id = legs_[leg].slot.proposal_id;
    sent.legs[leg].goal_id = legs_[leg].slot.goal_id;
    sent.legs[leg].mean_rollout = legs_[leg].slot.mean_rollout;
  }
  sent_.push_back(std::move(sent));
  while (sent_.size() > config_.policy_history) sent_.pop_front();
  counters_.policies_published += 1;
  return policy;
}

std::optional<motion::Policy> RolloutPlanner::start() {
  for (std::size_t leg = 0; leg < kLegs; ++leg) advance(leg);
  return publish();
}

UpdateSummary RolloutPlanner::summarise(std::size_t leg) {
  Leg& l = legs_[leg];
  UpdateSummary s;
  s.update = updates();
  s.leg = leg;
  const learning::Learner& sg = l.learner->shape_gain();
  s.leg_update = sg.updates();
  s.mean_cost = l.have_mean_cost ? l.batch_mean_cost : std::nan("");
  s.batch_cost = l.batch_cost_count > 0 ? l.batch_cost_sum / static_cast<double>(l.batch_cost_count)
                                        : std::nan("");
  s.best_cost = sg.state().best_cost;
  const learning::Distribution& d = sg.distribution();
  s.sigma = d.sigma;
  const learning::PolicyLayout& layout = l.learner->config().layout;
  double shape_sq = 0.0;
  double gain_sq = 0.0;
  std::size_t shape_n = 0;
  std::size_t gain_n = 0;
  for (std::size_t j = 0; j < kJoints; ++j) {
    if (!layout.learned[j]) continue;
    for (std::size_t k = 0; k < layout.n_shape(); ++k) {
      shape_sq += d.A.row(layout.shape_offset(j) + static_cast<Eigen::Index>(k)).squaredNorm();
      ++shape_n;
    }
    for (std::size_t k = 0; k < layout.n_gain(); ++k) {
      gain_sq += d.A.row(layout.gain_offset(j) + static_cast<Eigen::Index>(k)).squaredNorm();
      ++gain_n;
    }
  }
  s.exploration_shape_rad =
      shape_n > 0 ? d.sigma * std::sqrt(shape_sq / static_cast<double>(shape_n)) : 0.0;
  s.exploration_gain_nm_per_rad =
      gain_n > 0 ? d.sigma * std::sqrt(gain_sq / static_cast<double>(gain_n)) : 0.0;
  s.goal_updates = l.learner->goal() != nullptr ? l.learner->goal()->updates() : 0;
  l.batch_cost_sum = 0.0;
  l.batch_cost_count = 0;
  l.have_mean_cost = false;
  return s;
}

RecordOutcome RolloutPlanner::on_record(const RecordInput& record) {
  RecordOutcome out;
  counters_.records += 1;
  // A malformed record is refused before it is matched: the rollout it names stays out and
  // its next (good) cycle still counts.
  if (record.leg >= kLegs || !well_formed(record.cycle, config_.motion.recorder.points)) {
    counters_.bad_cycles += 1;
    out.verdict = RecordVerdict::kBadCycle;
    return out;
  }
  const std::size_t leg = record.leg;
  Leg& l = legs_[leg];
  l.records += 1;

  const auto it = std::find_if(sent_.rbegin(), sent_.rend(),
                               [&](const Sent& s) { return s.policy_id == record.policy_id; });
  if (it == sent_.rend()) {
    out.verdict = RecordVerdict::kUnknownPolicy;
    counters_.unknown_policy += 1;
  } else if (record.rollout_id != it->rollout_id) {
    if (record.rollout_id == 0) {
      out.verdict = RecordVerdict::kMeanCycle;
      counters_.mean_cycles += 1;
    } else {
      out.verdict = RecordVerdict::kRolloutMismatch;
      counters_.rollout_mismatch += 1;
    }
  } else if (it->legs[leg].proposal_id == 0 || !l.learner) {
    out.verdict = RecordVerdict::kMeanCycle;
    counters_.mean_cycles += 1;
  } else {
    const Slot& slot = it->legs[leg];
    learning::PolicyTellResult r;
    learning::GaitCycle cycle = record.cycle;
    cycle.leg = record.leg;
    try {
      r = l.learner->tell(slot.proposal_id, slot.goal_id, cycle);
    } catch (const std::exception&) {
      // A malformed cycle (the cost refuses it): the rollout is lost and proposed again.
      (void)l.learner->withdraw(slot.proposal_id);
      r.status = learning::TellStatus::kBadCost;
    }
    std::erase_if(l.waiting, [&](const Waiting& w) { return w.proposal_id == slot.proposal_id; });
    switch (r.status) {
      case learning::TellStatus::kUnknownId:
        out.verdict = RecordVerdict::kStale;
        counters_.stale += 1;
        break;
      case learning::TellStatus::kBadCost:
        out.verdict = RecordVerdict::kBadCycle;
        counters_.bad_cycles += 1;
        break;
      case learning::TellStatus::kAccepted:
      case learning::TellStatus::kUpdated:
        counters_.accepted += 1;
        out.total_cost = r.total_cost;
        out.goal_updated = r.goal_updated;
        if (slot.mean_rollout) {
          l.batch_mean_cost = r.total_cost;
          l.have_mean_cost = true;
        } else {
          l.batch_cost_sum += r.total_cost;
          l.batch_cost_count += 1;
        }
        out.verdict = r.status == learning::TellStatus::kUpdated ? RecordVerdict::kUpdated
                                                                 : RecordVerdict::kAccepted;
        if (out.verdict == RecordVerdict::kUpdated) out.update = summarise(leg);
        break;
    }
  }
  if (config_.explore) {
    advance(leg);
    out.policy = publish();
  }
  return out;
}

}  // namespace exo::learner
