#include "learning/learner.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/assert.hpp"

namespace exo::learning {

std::size_t default_rollouts_per_update(Algorithm algorithm, Eigen::Index n) {
  if (algorithm == Algorithm::kCmaes) {
    return 4 + static_cast<std::size_t>(std::floor(3.0 * std::log(static_cast<double>(n))));
  }
  return 10;
}

LearnerOptions LearnerOptions::from_config(const config::Node& node, LearnerOptions base) {
  LearnerOptions o = std::move(base);
  o.rollouts_per_update =
      node.get_or_in<std::size_t>("rollouts_per_update", o.rollouts_per_update, 0, 10000);
  o.reuse = node.get_or_in<std::size_t>("reuse", o.reuse, 0, 10000);
  o.updater = UpdaterParams::from_config(node, std::move(o.updater));
  return o;
}

LearnerConfig LearnerConfig::from_config(const config::Node& node, LearnerConfig base) {
  LearnerConfig c = std::move(base);
  c.algorithm = node.get_enum_or("algorithm", c.algorithm,
                                 {{"pi2", Algorithm::kPi2},
                                  {"pibb", Algorithm::kPibb},
                                  {"pi2_cmaes_full", Algorithm::kPi2CmaesFull},
                                  {"efficient_pi2_cmaes", Algorithm::kEfficientPi2Cmaes},
                                  {"cmaes", Algorithm::kCmaes}});
  c.options = LearnerOptions::from_config(node, std::move(c.options));
  return c;
}

namespace {
std::size_t resolve_k(Algorithm algorithm, const LearnerOptions& options, Eigen::Index n) {
  const std::size_t k = options.rollouts_per_update == 0 ? default_rollouts_per_update(algorithm, n)
                                                         : options.rollouts_per_update;
  if (algorithm == Algorithm::kCmaes && k < 2) {
    throw std::invalid_argument("learner: CMA-ES needs at least 2 rollouts per update");
  }
  return k;
}
}  // namespace

Learner::Learner(Algorithm algorithm, LearnerOptions options, ParameterBounds bounds,
                 const Distribution& initial, std::uint64_t seed)
    : algorithm_(algorithm),
      options_(std::move(options)),
      bounds_(std::move(bounds)),
      updater_(make_updater(algorithm_, options_.updater, initial.dim())),
      k_(resolve_k(algorithm_, options_, initial.dim())),
      rng_(seed) {
  bounds_.validate(initial.dim());
  Distribution start = initial;
  if (bounds_.clip(start.mean)) state_.bounds.clipped_means += 1;
  state_.algorithm = algorithm_;
  state_.search = updater_->initial_state(start);
  state_.rng = rng_.state();
  z_.resize(initial.dim());
}

Learner::Learner(Algorithm algorithm, LearnerOptions options, ParameterBounds bounds,
                 LearnerState state)
    : algorithm_(algorithm),
      options_(std::move(options)),
      bounds_(std::move(bounds)),
      updater_(make_updater(algorithm_, options_.updater, state.search.distribution.dim())),
      k_(resolve_k(algorithm_, options_, state.search.distribution.dim())),
      state_(std::move(state)),
      rng_(state_.rng) {
  check_state();
  // Proposals that were out when the state was saved are gone with the process; the rollouts
  // still missing from the batch are proposed again (with new ids).
  issued_fresh_ = state_.fresh.size();
  mean_issued_ = !std::isnan(state_.mean_cost);
  z_.resize(state_.search.distribution.dim());
}

void Learner::check_state() const {
  if (state_.algorithm != algorithm_) {
    throw std::invalid_argument("learner state: made by " +
                                std::string(algorithm_name(state_.algorithm)) + ", configured " +
                                std::string(algorithm_name(algorithm_)));
  }
  const Distribution& d = state_.search.distribution;
  const Eigen::Index n = d.dim();
  if (!d.valid()) throw std::invalid_argument("learner state: invalid distribution");
  bounds_.validate(n);
  const AdaptationState& a = state_.search.adaptation;
  if (a.p_c.size() != n) throw std::invalid_argument("learner state: evolution path size");
  const bool needs_c = algorithm_ == Algorithm::kPibb || algorithm_ == Algorithm::kPi2CmaesFull ||
                       algorithm_ == Algorithm::kCmaes;
  if (needs_c && (a.C.rows() != n || a.C.cols() != n)) {
    throw std::invalid_argument("learner state: covariance missing for this algorithm");
  }
  if (algorithm_ == Algorithm::kPibb && (a.scale.size() != n || !(a.scale.array() > 0.0).all())) {
    throw std::invalid_argument("learner state: PI^BB scale missing");
  }
  if (algorithm_ == Algorithm::kCmaes && a.p_sigma.size() != n) {
    throw std::invalid_argument("learner state: CMA-ES path missing");
  }
  if (state_.fresh.size() > k_) throw std::invalid_argument("learner state: batch larger than K");
  for (const auto* list : {&state_.fresh, &state_.reused}) {
    for (const Rollout& r : *list) {
      if (r.theta.size() != n) throw std::invalid_argument("learner state: rollout size");
    }
  }
  if (state_.next_id == 0) throw std::invalid_argument("learner state: rollout id 0");
}

const Eigen::VectorXd* Learner::outstanding_theta(std::uint64_t id) const {
  for (const Outstanding& o : outstanding_) {
    if (o.id == id) return &o.theta;
  }
  return nullptr;
}

Eigen::VectorXd Learner::bounded_mean() const {
  Eigen::VectorXd m = state_.search.distribution.mean;
  (void)bounds_.clip(m);
  return m;
}

std::optional<Proposal> Learner::propose() {
  const Distribution& d = state_.search.distribution;
  Proposal p;
  p.update_count = updates();
  if (updater_->needs_mean_cost() && !mean_issued_) {
    p.id = state_.next_id++;
    p.exploring = false;
    p.theta = bounded_mean();
    p.noise = Eigen::VectorXd::Zero(d.dim());
    mean_issued_ = true;
  } else if (issued_fresh_ < k_) {
    p.id = state_.next_id++;
    p.theta.resize(d.dim());
    d.sample(rng_, z_, p.theta);
    if (bounds_.mode == BoundsMode::kResample) {
      for (std::size_t i = 0; i < bounds_.max_resamples && !bounds_.contains(p.theta); ++i) {
        d.sample(rng_, z_, p.theta);
        state_.bounds.resampled += 1;
      }
    }
    if (bounds_.clip(p.theta)) state_.bounds.clipped_samples += 1;
    p.noise = p.theta - d.mean;
    issued_fresh_ += 1;
  } else {
    return std::nullopt;
  }
  state_.rng = rng_.state();
  EXO_INVARIANT(bounds_.contains(p.theta));
  outstanding_.push_back(Outstanding{p.id, !p.exploring, p.theta});
  return p;
}

bool Learner::withdraw(std::uint64_t id) {
  const auto it = std::find_if(outstanding_.begin(), outstanding_.end(),
                               [id](const Outstanding& o) { return o.id == id; });
  if (it == outstanding_.end()) return false;
  if (it->is_mean) {
    mean_issued_ = false;
  } else {
    issued_fresh_ -= 1;
  }
  outstanding_.erase(it);
  return true;
}

TellStatus Learner::tell(std::uint64_t id, const CostBreakdown& cost) {
  const auto it = std::find_if(outstanding_.begin(), outstanding_.end(),
                               [id](const Outstanding& o) { return o.id == id; });
  if (it == outstanding_.end()) {
    state_.discarded += 1;
    return TellStatus::kUnknownId;
  }
  const TimeBasis& basis = options_.updater.basis;
  const bool steps_ok = basis.empty() || cost.step_costs.size() == basis.steps();
  if (!cost.finite() || !steps_ok) {
    // The rollout is lost, not the slot: the same kind of proposal is made again.
    if (it->is_mean) {
      mean_issued_ = false;
    } else {
      issued_fresh_ -= 1;
    }
    outstanding_.erase(it);
    state_.discarded += 1;
    return TellStatus::kBadCost;
  }
  Rollout r{std::move(it->theta), cost};
  const bool is_mean = it->is_mean;
  outstanding_.erase(it);
  if (r.cost.total_cost < state_.best_cost) {
    state_.best_cost = r.cost.total_cost;
    state_.best_theta = r.theta;
  }
  if (is_mean) {
    state_.mean_cost = r.cost.total_cost;
  } else {
    state_.fresh.push_back(std::move(r));
  }
  const bool mean_ready = !updater_->needs_mean_cost() || !std::isnan(state_.mean_cost);
  if (state_.fresh.size() < k_ || !mean_ready) return TellStatus::kAccepted;
  run_update();
  return TellStatus::kUpdated;
}

void Learner::run_update() {
  std::vector<Rollout> all = state_.fresh;
  all.insert(all.end(), state_.reused.begin(), state_.reused.end());
  Batch batch;
  batch.rollouts = all;
  batch.fresh = state_.fresh.size();
  batch.mean_cost = state_.mean_cost;
  SearchState next = updater_->update(state_.search, batch, &last_report_);
  EXO_INVARIANT(next.distribution.valid());
  if (bounds_.clip(next.distribution.mean)) state_.bounds.clipped_means += 1;
  state_.search = std::move(next);

  if (options_.reuse > 0) {
    std::stable_sort(all.begin(), all.end(), [](const Rollout& a, const Rollout& b) {
      return a.cost.total_cost < b.cost.total_cost;
    });
    all.resize(std::min(all.size(), options_.reuse));
    state_.reused = std::move(all);
  }
  state_.fresh.clear();
  state_.mean_cost = std::numeric_limits<double>::quiet_NaN();
  issued_fresh_ = 0;
  mean_issued_ = false;
  outstanding_.clear();
}

}  // namespace exo::learning
