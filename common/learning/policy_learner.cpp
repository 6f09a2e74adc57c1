#include "learning/policy_learner.hpp"

#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace exo::learning {

std::size_t PolicyLayout::learned_count() const {
  std::size_t c = 0;
  for (bool l : learned) c += l ? 1 : 0;
  return c;
}

Eigen::Index PolicyLayout::dim() const {
  return static_cast<Eigen::Index>((n_shape() + n_gain()) * learned_count());
}

Eigen::Index PolicyLayout::goal_index(std::size_t joint) const {
  if (joint >= kJoints || !learned[joint]) return -1;
  Eigen::Index i = 0;
  for (std::size_t j = 0; j < joint; ++j) i += learned[j] ? 1 : 0;
  return i;
}

Eigen::Index PolicyLayout::shape_offset(std::size_t joint) const {
  const Eigen::Index i = goal_index(joint);
  return i < 0 ? -1 : i * static_cast<Eigen::Index>(n_shape() + n_gain());
}

Eigen::Index PolicyLayout::gain_offset(std::size_t joint) const {
  const Eigen::Index s = shape_offset(joint);
  return s < 0 ? -1 : s + static_cast<Eigen::Index>(n_shape());
}

namespace {
std::pair<double, double> read_range(const config::Node& node, std::string_view key,
                                     std::pair<double, double> fallback, bool required) {
  if (!required && !node.has(key)) return fallback;
  const std::vector<double> v = node.get_list<double>(key, 2, 2);
  if (!(v[0] < v[1])) node.fail(key, "expected [lower, upper] with lower < upper");
  return {v[0], v[1]};
}
}  // namespace

namespace {
void refuse(const config::Node& node, std::string_view key) {
  if (node.has(key)) {
    node.fail(key,
              "set by the motion configuration (the trajectory service's bounds); remove it here");
  }
}

PolicyLearnerConfig parse_policy_learner(const config::Node& node, const PolicyLimits* limits) {
  PolicyLearnerConfig c;
  c.goal.options.rollouts_per_update = 5;
  if (limits != nullptr) {
    for (std::string_view key : {"n_basis", "n_gain_basis", "initial_gain_nm_per_rad"})
      refuse(node, key);
    if (limits->n_shape < 1 || limits->n_shape > 64 || limits->n_gain < 1 || limits->n_gain > 64) {
      node.fail("n_basis", "the motion configuration's basis counts must be in [1, 64]");
    }
    c.layout.n_basis = limits->n_shape;
    c.layout.n_gain_basis = limits->n_gain;
  } else {
    c.layout.n_basis = node.get_or_in<std::size_t>("n_basis", c.layout.n_basis, 1, 64);
    c.layout.n_gain_basis = node.get_or_in<std::size_t>("n_gain_basis", 0, 0, 64);
  }
  if (node.has("joints")) {
    c.layout.learned.fill(false);
    const std::vector<std::string> names = node.get_list<std::string>("joints", 1, kJoints);
    for (const std::string& name : names) {
      bool found = false;
      for (std::size_t j = 0; j < kJoints; ++j) {
        if (kJointNames[j] == name) {
          if (c.layout.learned[j]) node.fail("joints", "joint '" + name + "' listed twice");
          c.layout.learned[j] = true;
          found = true;
        }
      }
      if (!found) {
        node.fail("joints",
                  "'" + name + "' is not one of: right_hip, right_knee, left_hip, left_knee");
      }
    }
  }
  c.seed = node.get_or<std::uint64_t>("seed", c.seed);
  c.sigma = node.get_or_in("sigma", c.sigma, 1e-9, 1e9);
  c.cycles_per_sequence =
      node.get_or_in<std::size_t>("cycles_per_sequence", c.cycles_per_sequence, 1, 10000);
  c.learn_goal = node.get_or("learn_goal", c.learn_goal);
  if (limits != nullptr) {
    c.initial_gain_nm_per_rad = limits->initial_gain_nm_per_rad;
  } else {
    c.initial_gain_nm_per_rad =
        node.get_or_in("initial_gain_nm_per_rad", c.initial_gain_nm_per_rad, 10.0, 1e4);
  }
  if (auto e = node.child_if("exploration")) {
    c.shape_exploration_rad = e->get_or_in("shape_rad", c.shape_exploration_rad, 1e-9, 10.0);
    c.gain_exploration_nm_per_rad =
        e->get_or_in("gain_nm_per_rad", c.gain_exploration_nm_per_rad, 1e-9, 1e4);
    c.goal_exploration_rad = e->get_or_in("goal_rad", c.goal_exploration_rad, 1e-9, 10.0);
  }
  const std::optional<config::Node> bounds_node =
      limits != nullptr ? node.child_if("bounds")
                        : std::optional<config::Node>(node.child("bounds"));
  const config::Node b = bounds_node ? *bounds_node : config::Document::empty().root();
  c.bounds_mode = b.get_enum_or("mode", c.bounds_mode,
                                {{"clip", BoundsMode::kClip}, {"resample", BoundsMode::kResample}});
  c.max_resamples = b.get_or_in<std::size_t>("max_resamples", c.max_resamples, 0, 10000);
  if (limits != nullptr) {
    for (std::string_view key : {"shape_rad", "gain_nm_per_rad", "goal_min_rad", "goal_max_rad"})
      refuse(b, key);
    c.shape_min_rad = -limits->shape_max_abs_rad;
    c.shape_max_rad = limits->shape_max_abs_rad;
    c.gain_min_nm_per_rad = limits->gain_min_nm_per_rad;
    c.gain_max_nm_per_rad = limits->gain_max_nm_per_rad;
    c.goal_min_rad = limits->goal_min_rad;
    c.goal_max_rad = limits->goal_max_rad;
    if (c.gain_min_nm_per_rad < 10.0) {
      node.fail("bounds", "the motion configuration's kp_min_nm_per_rad is below 10 N m/rad");
    }
  } else {
    std::tie(c.shape_min_rad, c.shape_max_rad) =
        read_range(b, "shape_rad", {c.shape_min_rad, c.shape_max_rad}, false);
    std::tie(c.gain_min_nm_per_rad, c.gain_max_nm_per_rad) =
        read_range(b, "gain_nm_per_rad", {}, true);
    if (c.gain_min_nm_per_rad < 10.0) {
      b.fail("gain_nm_per_rad",
             "K_min must be at least 10 N m/rad (the trajectory service's floor)");
    }
    for (const auto& [key, target] :
         {std::pair<std::string_view, JointVector*>{"goal_min_rad", &c.goal_min_rad},
          std::pair<std::string_view, JointVector*>{"goal_max_rad", &c.goal_max_rad}}) {
      if (!b.has(key)) continue;
      const std::vector<double> v = b.get_list<double>(key, kJoints, kJoints);
      for (std::size_t j = 0; j < kJoints; ++j) (*target)[static_cast<Eigen::Index>(j)] = v[j];
    }
  }
  for (std::size_t j = 0; j < kJoints; ++j) {
    const auto jj = static_cast<Eigen::Index>(j);
    if (!(c.goal_min_rad[jj] < c.goal_max_rad[jj])) {
      b.fail("goal_max_rad", "must be above goal_min_rad for " + std::string(kJointNames[j]));
    }
  }
  if (c.initial_gain_nm_per_rad < c.gain_min_nm_per_rad ||
      c.initial_gain_nm_per_rad > c.gain_max_nm_per_rad) {
    node.fail("initial_gain_nm_per_rad", "outside bounds.gain_nm_per_rad");
  }
  if (auto w = node.child_if("control_weight")) {
    c.control_weight_shape = w->get_or_in("shape", c.control_weight_shape, 0.0, 1e9);
    c.control_weight_gain = w->get_or_in("gain", c.control_weight_gain, 0.0, 1e9);
  }
  if (auto s = node.child_if("shape_gain"))
    c.shape_gain = LearnerConfig::from_config(*s, c.shape_gain);
  if (auto g = node.child_if("goal")) c.goal = LearnerConfig::from_config(*g, c.goal);
  if (auto cost = node.child_if("cost")) c.cost = CostConfig::from_config(*cost);
  return c;
}
}  // namespace

PolicyLearnerConfig PolicyLearnerConfig::from_config(const config::Node& node) {
  return parse_policy_learner(node, nullptr);
}

PolicyLearnerConfig PolicyLearnerConfig::from_config(const config::Node& node,
                                                     const PolicyLimits& limits) {
  return parse_policy_learner(node, &limits);
}

Eigen::VectorXd PolicyLearner::control_weights(const PolicyLearnerConfig& c) {
  Eigen::VectorXd r(c.layout.dim());
  for (std::size_t j = 0; j < kJoints; ++j) {
    if (!c.layout.learned[j]) continue;
    const auto ns = static_cast<Eigen::Index>(c.layout.n_shape());
    const auto ng = static_cast<Eigen::Index>(c.layout.n_gain());
    r.segment(c.layout.shape_offset(j), ns).setConstant(c.control_weight_shape);
    r.segment(c.layout.gain_offset(j), ng).setConstant(c.control_weight_gain);
  }
  return r;
}

LearnerOptions PolicyLearner::shape_gain_options(const PolicyLearnerConfig& c,
                                                 const std::optional<PolicyActivations>& a) {
  LearnerOptions o = c.shape_gain.options;
  // PI^2 must weigh the same control cost that the cost function charges (Eq. 21).
  o.updater.control_weights = control_weights(c);
  o.updater.basis = TimeBasis{};
  if (a) {
    const auto ns = static_cast<Eigen::Index>(c.layout.n_shape());
    const auto ng = static_cast<Eigen::Index>(c.layout.n_gain());
    for (std::size_t j = 0; j < kJoints; ++j) {
      if (!c.layout.learned[j]) continue;
      if (a->shape[j].cols() != ns || a->gain[j].cols() != ng) {
        throw std::invalid_argument("policy learner: activations of joint " +
                                    std::string(kJointNames[j]) +
                                    " need n_shape and n_gain columns");
      }
      o.updater.basis.blocks.push_back(BasisBlock{c.layout.shape_offset(j), a->shape[j]});
      o.updater.basis.blocks.push_back(BasisBlock{c.layout.gain_offset(j), a->gain[j]});
    }
    o.updater.basis.validate(c.layout.dim());
  }
  return o;
}

ParameterBounds PolicyLearner::shape_gain_bounds(const PolicyLearnerConfig& c) {
  ParameterBounds b;
  b.mode = c.bounds_mode;
  b.max_resamples = c.max_resamples;
  b.lower.resize(c.layout.dim());
  b.upper.resize(c.layout.dim());
  const auto ns = static_cast<Eigen::Index>(c.layout.n_shape());
  const auto ng = static_cast<Eigen::Index>(c.layout.n_gain());
  for (std::size_t j = 0; j < kJoints; ++j) {
    if (!c.layout.learned[j]) continue;
    b.lower.segment(c.layout.shape_offset(j), ns).setConstant(c.shape_min_rad);
    b.upper.segment(c.layout.shape_offset(j), ns).setConstant(c.shape_max_rad);
    b.lower.segment(c.layout.gain_offset(j), ng).setConstant(c.gain_min_nm_per_rad);
    b.upper.segment(c.layout.gain_offset(j), ng).setConstant(c.gain_max_nm_per_rad);
  }
  return b;
}

ParameterBounds PolicyLearner::goal_bounds(const PolicyLearnerConfig& c) {
  ParameterBounds b;
  b.mode = c.bounds_mode;
  b.max_resamples = c.max_resamples;
  const auto n = static_cast<Eigen::Index>(c.layout.learned_count());
  b.lower.resize(n);
  b.upper.resize(n);
  for (std::size_t j = 0; j < kJoints; ++j) {
    const Eigen::Index i = c.layout.goal_index(j);
    if (i < 0) continue;
    b.lower[i] = c.goal_min_rad[static_cast<Eigen::Index>(j)];
    b.upper[i] = c.goal_max_rad[static_cast<Eigen::Index>(j)];
  }
  return b;
}

namespace {

void check_config(const PolicyLearnerConfig& c) {
  if (c.layout.learned_count() == 0)
    throw std::invalid_argument("policy learner: no joint learned");
  if (c.layout.n_basis == 0 || c.layout.n_basis > 64 || c.layout.n_gain_basis > 64) {
    throw std::invalid_argument("policy learner: n_basis and n_gain_basis must be in [1, 64]");
  }
  if (c.gain_min_nm_per_rad < 10.0 || !(c.gain_min_nm_per_rad < c.gain_max_nm_per_rad)) {
    throw std::invalid_argument("policy learner: gain bounds must satisfy 10 <= K_min < K_max");
  }
}

Distribution initial_shape_gain(const PolicyLearnerConfig& c, const PolicyInit& init) {
  check_config(c);
  const auto nb = static_cast<Eigen::Index>(c.layout.n_shape());
  const auto ng = static_cast<Eigen::Index>(c.layout.n_gain());
  Eigen::VectorXd mean(c.layout.dim());
  Eigen::VectorXd scale(c.layout.dim());
  for (std::size_t j = 0; j < kJoints; ++j) {
    if (!c.layout.learned[j]) continue;
    if (init.shape_weights[j].size() != nb) {
      throw std::invalid_argument("policy learner: initial shape weights of " +
                                  std::string(kJointNames[j]) + " need n_basis entries");
    }
    mean.segment(c.layout.shape_offset(j), nb) = init.shape_weights[j];
    mean.segment(c.layout.gain_offset(j), ng).setConstant(c.initial_gain_nm_per_rad);
    scale.segment(c.layout.shape_offset(j), nb).setConstant(c.shape_exploration_rad);
    scale.segment(c.layout.gain_offset(j), ng).setConstant(c.gain_exploration_nm_per_rad);
  }
  return Distribution::diagonal(mean, c.sigma, scale);
}

// The shape/gain state of a checkpoint, refused with a clear message before the Learner sees
// it when it does not fit the configured layout.
LearnerState checked_state(const PolicyLearnerConfig& c, LearnerState state) {
  check_config(c);
  if (state.search.distribution.dim() != c.layout.dim()) {
    throw std::invalid_argument(
        "policy learner: checkpoint has " + std::to_string(state.search.distribution.dim()) +
        " shape/gain parameters, the configuration " + std::to_string(c.layout.dim()));
  }
  return state;
}

Distribution initial_goal(const PolicyLearnerConfig& c, const PolicyInit& init) {
  Eigen::VectorXd mean(static_cast<Eigen::Index>(c.layout.learned_count()));
  for (std::size_t j = 0; j < kJoints; ++j) {
    const Eigen::Index i = c.layout.goal_index(j);
    if (i >= 0) mean[i] = init.goal_rad[static_cast<Eigen::Index>(j)];
  }
  return Distribution::diagonal(mean, c.sigma,
                                Eigen::VectorXd::Constant(mean.size(), c.goal_exploration_rad));
}

}  // namespace

PolicyLearner::PolicyLearner(PolicyLearnerConfig config, const PolicyInit& init,
                             const std::optional<PolicyActivations>& activations)
    : config_(std::move(config)),
      init_goal_(init.goal_rad),
      cost_(config_.cost, control_weights(config_)),
      shape_gain_(config_.shape_gain.algorithm, shape_gain_options(config_, activations),
                  shape_gain_bounds(config_), initial_shape_gain(config_, init), config_.seed) {
  if (config_.learn_goal) {
    // A different stream for the goals, so their draws do not shift the shape/gain samples.
    goal_.emplace(config_.goal.algorithm, config_.goal.options, goal_bounds(config_),
                  initial_goal(config_, init), config_.seed ^ 0x6A09E667F3BCC909ULL);
  }
}

PolicyLearner::PolicyLearner(PolicyLearnerConfig config, const PolicyInit& init,
                             const std::optional<PolicyActivations>& activations,
                             LearningState state)
    : config_(std::move(config)),
      init_goal_(init.goal_rad),
      cost_(config_.cost, control_weights(config_)),
      shape_gain_(config_.shape_gain.algorithm, shape_gain_options(config_, activations),
                  shape_gain_bounds(config_), checked_state(config_, std::move(state.shape_gain))),
      cycles_(state.cycles),
      goal_cycles_skipped_(state.goal_cycles_skipped) {
  if (config_.learn_goal != state.goal.has_value()) {
    throw std::invalid_argument(
        "policy learner: checkpoint and configuration disagree on goal learning");
  }
  if (state.goal) {
    if (state.goal->search.distribution.dim() !=
        static_cast<Eigen::Index>(config_.layout.learned_count())) {
      throw std::invalid_argument("policy learner: checkpoint goal size does not match");
    }
    goal_.emplace(config_.goal.algorithm, config_.goal.options, goal_bounds(config_),
                  std::move(*state.goal));
  }
}

JointVector PolicyLearner::full_goal(const Eigen::VectorXd& learned_goals) const {
  JointVector g = init_goal_;
  for (std::size_t j = 0; j < kJoints; ++j) {
    const Eigen::Index i = config_.layout.goal_index(j);
    if (i >= 0) g[static_cast<Eigen::Index>(j)] = learned_goals[i];
  }
  return g;
}

std::optional<PolicyProposal> PolicyLearner::propose() {
  std::optional<Proposal> p = shape_gain_.propose();
  if (!p) return std::nullopt;
  PolicyProposal out;
  out.id = p->id;
  out.exploring = p->exploring;
  out.theta = std::move(p->theta);
  out.noise = std::move(p->noise);
  out.update_count = p->update_count;
  if (goal_) {
    if (!goal_current_) goal_current_ = goal_->propose();
    if (goal_current_) {
      out.goal_id = goal_current_->id;
      out.goal_exploring = goal_current_->exploring;
      out.goal_rad = full_goal(goal_current_->theta);
      for (std::size_t j = 0; j < kJoints; ++j) {
        const Eigen::Index i = config_.layout.goal_index(j);
        if (i >= 0) out.goal_noise_rad[static_cast<Eigen::Index>(j)] = goal_current_->noise[i];
      }
    } else {
      out.goal_rad = full_goal(goal_->bounded_mean());
    }
  } else {
    out.goal_rad = init_goal_;
  }
  return out;
}

PolicyProposal PolicyLearner::mean_policy() const {
  PolicyProposal out;
  out.exploring = false;
  out.theta = shape_gain_.bounded_mean();
  out.noise = Eigen::VectorXd::Zero(out.theta.size());
  out.update_count = shape_gain_.updates();
  out.goal_rad = goal_ ? full_goal(goal_->bounded_mean()) : init_goal_;
  return out;
}

bool PolicyLearner::withdraw(std::uint64_t id) { return shape_gain_.withdraw(id); }

PolicyTellResult PolicyLearner::tell(std::uint64_t id, std::uint64_t goal_id,
                                     const GaitCycle& cycle) {
  PolicyTellResult result;
  const Eigen::VectorXd* theta = shape_gain_.outstanding_theta(id);
  if (theta == nullptr) {
    result.status = shape_gain_.tell(id, CostBreakdown{});  // counts the discard
    return result;
  }
  CostBreakdown cost;
  if (cycle.points.empty()) {
    cost = CostBreakdown::scalar(std::numeric_limits<double>::quiet_NaN());
  } else {
    cost = cost_.evaluate(cycle, *theta);
  }
  result.total_cost = cost.total_cost;
  result.status = shape_gain_.tell(id, cost);
  if (result.status != TellStatus::kAccepted && result.status != TellStatus::kUpdated) {
    result.total_cost = 0.0;
    return result;
  }
  cycles_ += 1;
  if (!goal_) return result;
  if (!goal_current_ || goal_id != goal_current_->id) {
    goal_cycles_skipped_ += 1;
    return result;
  }
  sequence_cost_ += cost.total_cost;
  sequence_cycles_ += 1;
  if (sequence_cycles_ >= config_.cycles_per_sequence) {
    const TellStatus s = goal_->tell(goal_current_->id, CostBreakdown::scalar(sequence_cost_));
    result.goal_updated = s == TellStatus::kUpdated;
    goal_current_.reset();
    sequence_cycles_ = 0;
    sequence_cost_ = 0.0;
  }
  return result;
}

LearningState PolicyLearner::state() const {
  LearningState s;
  s.shape_gain = shape_gain_.state();
  if (goal_) s.goal = goal_->state();
  s.cycles = cycles_;
  s.goal_cycles_skipped = goal_cycles_skipped_;
  return s;
}

}  // namespace exo::learning
