#pragma once
/// The updater interface: given the search state and the rollouts of one update, return the
/// updated state. One implementation per algorithm (updaters.hpp); the Learner (learner.hpp)
/// only calls this interface.
///
/// The updaters themselves are stateless (parameters only); everything that evolves between
/// updates - the distribution, the smoothed success rate, the evolution paths - is the plain
/// SearchState, so it can be checkpointed and the update can be tested as a pure function.
/// Not real-time safe (allocates).

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string_view>

#include "config/config.hpp"
#include "learning/distribution.hpp"
#include "learning/rollout.hpp"

namespace exo::learning {

/// The algorithms of the paper's Section 5.1 and the two references.
enum class Algorithm {
  kPi2,   ///< PI^2 with fixed exploration Sigma = lambda R^-1 (Theodorou et al. 2010)
  kPibb,  ///< PI^BB: reward-weighted averaging with covariance adaptation (Stulp & Sigaud 2012)
  kPi2CmaesFull,       ///< PI^2-CMA-ES keeping the full covariance and its Cholesky factor, O(n^3)
  kEfficientPi2Cmaes,  ///< Efficient PI^2-CMA-ES: rank-one updates of A and A_inv, O(n^2) (Alg.
                       ///< 1-3)
  kCmaes,              ///< (mu/mu_w, lambda)-CMA-ES with CSA, rank-one and rank-mu (Hansen)
};

/// Names used in configuration files, on the command line and in JSON output.
std::string_view algorithm_name(Algorithm a);
/// Inverse of algorithm_name; nullopt for an unknown name.
std::optional<Algorithm> algorithm_from_name(std::string_view name);
/// All algorithms, in the order of the enum.
inline constexpr Algorithm kAllAlgorithms[] = {Algorithm::kPi2, Algorithm::kPibb,
                                               Algorithm::kPi2CmaesFull,
                                               Algorithm::kEfficientPi2Cmaes, Algorithm::kCmaes};

/// What counts as a success for the step-size rule of Algorithm 2 (docs/learning.md explains
/// the choice). All three compare against the cost of the current mean, evaluated as one
/// rollout with exploration off at the start of each batch.
enum class SuccessRule {
  /// Success value = fraction of the fresh rollouts cheaper than the mean: the (1+lambda)
  /// generalisation of the 1/5-th rule (default).
  kFractionBetterThanMean,
  /// Indicator: the cheapest fresh rollout is cheaper than the mean ("candidate elitism").
  kBestBetterThanMean,
  /// Indicator: the mean of this batch is cheaper than the mean of the previous batch, i.e. the
  /// last update was an improvement (known one update late).
  kMeanImproved,
};
std::string_view success_rule_name(SuccessRule r);

/// Step-size and covariance constants of the (1+1)-CMA-ES family (paper Table 1).
struct CmaConstants {
  double d = 0.0;         ///< step-size damping
  double p_target = 0.0;  ///< target success rate
  double c_p = 0.0;       ///< success-rate smoothing
  double c_c = 0.0;       ///< evolution-path smoothing
  double c_cov = 0.0;     ///< covariance learning rate
  double p_thresh = 0.0;  ///< success rate above which the path is stalled
  /// Table 1: d = 1 + n/2, p_target = 2/11, c_p = 1/12, c_c = 2/(n+2), c_cov = 2/(n^2+6),
  /// p_thresh = 0.44.
  static CmaConstants table1(Eigen::Index n);
};

/// Every parameter of every updater. Configuration keys are documented in docs/learning.md.
struct UpdaterParams {
  double h = 10.0;  ///< eliteness of the PI^2 probabilities (all but CMA-ES)
  SuccessRule success_rule = SuccessRule::kFractionBetterThanMean;
  /// Overrides of Table 1; unset entries take their n-dependent default.
  std::optional<double> d, p_target, c_p, c_c, c_cov, p_thresh;
  /// Scale the mean step by sqrt(mu_eff) before it enters the evolution path, so that p_c has
  /// the distribution N(0, C) under random selection whatever the number of rollouts (as in
  /// CMA-ES). With one rollout per update this is Algorithm 3 unchanged.
  bool path_uses_mu_eff = true;
  /// Weight of the reward-weighted sample covariance (rank-mu term, Stulp & Sigaud's PI^2-CMA)
  /// in the full-covariance variant. 0 makes it the exact O(n^3) twin of the efficient one.
  double c_mu = 0.0;
  double pibb_learning_rate = 1.0;     ///< PI^BB: Sigma' = (1 - lr) Sigma + lr Sigma_weighted
  double pibb_min_eigen_ratio = 0.01;  ///< PI^BB: eigenvalues kept >= ratio * largest
  /// diag(R) of the control cost, for PI^2's cost-to-go (Eq. 21) and projection (Eq. 22).
  /// Not a configuration key here: PolicyLearner copies it from the cost's weights.
  Eigen::VectorXd control_weights;
  /// Time structure of the rollouts; empty for black-box problems. Set by PolicyLearner.
  TimeBasis basis;

  /// Table 1 with the overrides applied, for dimension n.
  CmaConstants constants(Eigen::Index n) const;

  /// Reads the keys `h`, `success_rule`, `path_uses_mu_eff`, `c_mu`, `table1: {d, p_target,
  /// c_p, c_c, c_cov, p_thresh}` and `pibb: {learning_rate, min_eigen_ratio}`; keys that are
  /// absent keep their value in `base`. Throws config::ConfigError.
  static UpdaterParams from_config(const config::Node& node, UpdaterParams base);
  static UpdaterParams from_config(const config::Node& node) { return from_config(node, {}); }
};

/// Everything of the adaptation that lives between updates, besides the distribution.
struct AdaptationState {
  double p_succ = 0.0;      ///< smoothed success rate (Algorithm 2)
  Eigen::VectorXd p_c;      ///< evolution path of the covariance (Algorithm 3, CMA-ES)
  Eigen::VectorXd p_sigma;  ///< conjugate evolution path (CMA-ES's CSA only)
  /// Explicit shape covariance A A^T, kept only by the algorithms that need it (PI^2-CMA-ES
  /// full, CMA-ES, PI^BB); empty otherwise.
  Eigen::MatrixXd C;
  /// PI^BB: standard deviation of each parameter in the initial distribution (its units), the
  /// scale its eigenvalue floor is taken in; empty for the other algorithms.
  Eigen::VectorXd scale;
  /// Cost of the mean of the previous batch (SuccessRule::kMeanImproved); NaN if none yet.
  double last_mean_cost = std::numeric_limits<double>::quiet_NaN();
  std::uint64_t updates = 0;  ///< updates applied so far
};

/// The evolving state of one learner's search.
struct SearchState {
  Distribution distribution;
  AdaptationState adaptation;
};

/// What one update did, for progress lines, logs and tests.
struct UpdateReport {
  double success = std::numeric_limits<double>::quiet_NaN();  ///< success value (Algorithm 2)
  double p_succ = std::numeric_limits<double>::quiet_NaN();
  /// Coefficients of C' = alpha C + beta p_c p_c^T (Algorithm 3); NaN for other algorithms.
  double alpha = std::numeric_limits<double>::quiet_NaN();
  double beta = std::numeric_limits<double>::quiet_NaN();
  bool path_stalled = false;  ///< Algorithm 3 took the p_succ > p_thresh branch
  double mu_eff = std::numeric_limits<double>::quiet_NaN();  ///< 1 / sum P_k^2
  double mean_shift = 0.0;                                   ///< ||theta' - theta||
  bool covariance_kept = false;  ///< an O(n^3) variant kept the old factor (not positive definite)
};

/// One update rule. Implementations are immutable after construction and thread-compatible.
class Updater {
 public:
  Updater() = default;
  virtual ~Updater() = default;
  // An interface: held through unique_ptr, never copied (no slicing).
  Updater(const Updater&) = delete;
  Updater& operator=(const Updater&) = delete;
  Updater(Updater&&) = delete;
  Updater& operator=(Updater&&) = delete;
  virtual Algorithm algorithm() const = 0;
  /// True when Batch::mean_cost must be given (the success rules of Algorithm 2).
  virtual bool needs_mean_cost() const { return false; }
  /// The state to start from: the distribution (possibly refactored) and fresh adaptation.
  virtual SearchState initial_state(const Distribution& distribution) const;
  /// One update from `batch`. Throws std::invalid_argument on a malformed batch (empty, sizes,
  /// non-finite costs, missing mean cost). O(n^2) for PI^2 and the efficient PI^2-CMA-ES,
  /// O(n^3) for the others.
  [[nodiscard]] virtual SearchState update(const SearchState& current, const Batch& batch,
                                           UpdateReport* report = nullptr) const = 0;
};

/// The updater of an algorithm for n parameters. Throws std::invalid_argument for bad params.
std::unique_ptr<Updater> make_updater(Algorithm algorithm, const UpdaterParams& params,
                                      Eigen::Index n);

}  // namespace exo::learning
