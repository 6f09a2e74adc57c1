#pragma once
/// Ask-and-tell driver of one search: proposes the parameters of the next rollout, takes the
/// cost of each rollout as it arrives, and updates the distribution once a batch of K rollouts
/// (plus the mean's rollout when the updater needs it) is complete.
///
/// This is the shape the exo_learner service needs (one CycleRecord at a time, out of order is
/// fine, unknown ids are discarded and counted) and the optimisation loop of exo_optimize uses
/// the very same object. Every proposal is inside the configured bounds.
/// Not real-time safe (allocates); single-threaded use.

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "config/config.hpp"
#include "learning/bounds.hpp"
#include "learning/distribution.hpp"
#include "learning/rng.hpp"
#include "learning/rollout.hpp"
#include "learning/updater.hpp"

namespace exo::learning {

/// Batch and reuse settings plus the updater's parameters.
struct LearnerOptions {
  /// K: fresh rollouts per update. 0 picks the algorithm's default: 4 + floor(3 ln n) for
  /// CMA-ES (its lambda), 10 for the PI^2 family (as in Stulp & Sigaud 2012).
  std::size_t rollouts_per_update = 0;
  /// Best earlier rollouts carried into the next update (0: none, the default).
  std::size_t reuse = 0;
  UpdaterParams updater;

  /// Reads `rollouts_per_update`, `reuse` and the UpdaterParams keys from `node`; absent keys
  /// keep their value in `base`. Throws config::ConfigError.
  static LearnerOptions from_config(const config::Node& node, LearnerOptions base);
  static LearnerOptions from_config(const config::Node& node) { return from_config(node, {}); }
};

/// Algorithm plus options, as one configuration block (`algorithm: efficient_pi2_cmaes`, ...).
struct LearnerConfig {
  Algorithm algorithm = Algorithm::kEfficientPi2Cmaes;
  LearnerOptions options;
  static LearnerConfig from_config(const config::Node& node, LearnerConfig base);
  static LearnerConfig from_config(const config::Node& node) { return from_config(node, {}); }
};

/// Parameters for the next rollout.
struct Proposal {
  std::uint64_t id = 0;            ///< unique and > 0 for the life of the learning state
  bool exploring = true;           ///< false: this is the mean (exploration off)
  Eigen::VectorXd theta;           ///< parameters to run, inside the bounds
  Eigen::VectorXd noise;           ///< theta - mean (zero for the mean)
  std::uint64_t update_count = 0;  ///< updates done when it was proposed
};

/// Everything a Learner needs to continue exactly where it stopped (checkpoint.hpp stores it).
struct LearnerState {
  Algorithm algorithm = Algorithm::kEfficientPi2Cmaes;  ///< the updater that made this state
  SearchState search;
  RngState rng;
  std::uint64_t next_id = 1;
  std::vector<Rollout> fresh;  ///< rollouts of the current batch received so far
  double mean_cost = std::numeric_limits<double>::quiet_NaN();  ///< current mean's cost, if in
  std::vector<Rollout> reused;  ///< rollouts carried from earlier updates
  Eigen::VectorXd best_theta;   ///< cheapest parameters seen (empty before the first rollout)
  double best_cost = std::numeric_limits<double>::infinity();
  BoundsCounters bounds;
  std::uint64_t discarded = 0;  ///< tells refused: unknown id, non-finite or malformed cost
};

/// Result of Learner::tell.
enum class TellStatus {
  kAccepted,   ///< stored; the batch is not complete yet
  kUpdated,    ///< stored, and the distribution was updated
  kUnknownId,  ///< no outstanding proposal has this id (discarded, counted)
  kBadCost,    ///< non-finite, or per-step costs that do not match the time basis (counted)
};

class Learner {
 public:
  /// A fresh learner. Throws std::invalid_argument if the sizes of initial, bounds and the
  /// updater parameters disagree. The initial mean is clipped into the bounds.
  Learner(Algorithm algorithm, LearnerOptions options, ParameterBounds bounds,
          const Distribution& initial, std::uint64_t seed);
  /// Resumes from a stored state. Throws std::invalid_argument if it does not fit.
  Learner(Algorithm algorithm, LearnerOptions options, ParameterBounds bounds, LearnerState state);

  /// The next rollout to run: first the mean (when the updater needs its cost), then the K
  /// samples of the batch. nullopt when every rollout of the batch is out and the learner
  /// waits for costs (the caller may then run the mean, unreported).
  [[nodiscard]] std::optional<Proposal> propose();
  /// Forgets an outstanding proposal without a cost (it will never run); its slot in the batch
  /// is proposed again. False if `id` is not outstanding. Not counted as a discard.
  bool withdraw(std::uint64_t id);
  /// Reports the cost of a proposal; updates when the batch is complete.
  [[nodiscard]] TellStatus tell(std::uint64_t id, const CostBreakdown& cost);

  const LearnerState& state() const { return state_; }
  const Distribution& distribution() const { return state_.search.distribution; }
  /// The current mean clipped into the bounds: the policy to run with exploration off.
  Eigen::VectorXd bounded_mean() const;
  const UpdateReport& last_report() const { return last_report_; }
  std::uint64_t updates() const { return state_.search.adaptation.updates; }
  std::size_t rollouts_per_update() const { return k_; }
  std::size_t outstanding() const { return outstanding_.size(); }
  Algorithm algorithm() const { return algorithm_; }
  const Updater& updater() const { return *updater_; }
  const ParameterBounds& bounds() const { return bounds_; }
  /// Parameters of an outstanding proposal, nullptr if `id` is not outstanding.
  const Eigen::VectorXd* outstanding_theta(std::uint64_t id) const;

 private:
  struct Outstanding {
    std::uint64_t id;
    bool is_mean;
    Eigen::VectorXd theta;
  };
  void check_state() const;
  void run_update();

  Algorithm algorithm_;
  LearnerOptions options_;
  ParameterBounds bounds_;
  std::unique_ptr<Updater> updater_;
  std::size_t k_ = 0;
  LearnerState state_;
  Rng rng_;
  std::vector<Outstanding> outstanding_;
  std::size_t issued_fresh_ = 0;
  bool mean_issued_ = false;
  UpdateReport last_report_;
  Eigen::VectorXd z_;
};

/// K for an algorithm when LearnerOptions::rollouts_per_update is 0.
std::size_t default_rollouts_per_update(Algorithm algorithm, Eigen::Index n);

}  // namespace exo::learning
