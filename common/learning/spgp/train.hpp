#pragma once
/// Training of one SPGP joint model: normalisation, pseudo-input initialisation, and L-BFGS
/// maximisation of the FITC log marginal likelihood over the ARD length scales, the signal and
/// noise variances (log space) and the M pseudo-input locations (Snelson & Ghahramani 2006).
/// By default in two stages: (1) the hyperparameters with the pseudo-inputs held at their
/// initial positions (this estimates the noise variance), (2) the pseudo-inputs, length scales
/// and signal variance with the noise variance held at that estimate. Optimised jointly, FITC's
/// evidence is increased without bound by driving sigma^2 to its floor while the input-dependent
/// term Lambda models the noise, which overfits noisy data (docs/spgp.md, "Noise variance").
/// Not real-time: runs in the learner (or a tool), O(N M^2) per likelihood evaluation.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "config/config.hpp"
#include "learning/spgp/lbfgs.hpp"
#include "learning/spgp/model.hpp"

namespace exo::spgp {

/// How the pseudo-inputs start.
enum class InducingInit : std::uint8_t {
  kKMeans,        ///< k-means++ seeding, then Lloyd iterations (seeded)
  kRandomSubset,  ///< M distinct training inputs drawn at random (seeded)
};

/// Settings of `train`.
struct TrainingOptions {
  std::size_t num_inducing = 50;  ///< M, 1..kMaxInducing, <= N
  InducingInit init = InducingInit::kKMeans;
  int kmeans_iterations = 15;         ///< Lloyd iterations after k-means++ seeding
  std::uint64_t seed = 1;             ///< seed of the initialisation
  double initial_length_scale = 1.0;  ///< start of every l_d, normalised input units
  double initial_noise_ratio = 0.01;  ///< start of sigma^2 as a fraction of var(y)
  double noise_floor_ratio = 1e-6;    ///< sigma^2 >= this * var(y) (keeps Gamma invertible)
  /// Stage 1: at most this many L-BFGS iterations over the hyperparameters only (pseudo-inputs
  /// held); 0 skips it. Counted in `optimiser.max_iterations` / `max_evaluations` (totals).
  int warm_start_iterations = 100;
  /// Stage 2 keeps sigma^2 at its stage-1 value (at `initial_noise_ratio` var(y) without a
  /// warm start); false optimises it jointly with everything else (FITC's noise collapse).
  bool hold_noise = true;
  LbfgsOptions optimiser;  ///< iteration and tolerance settings (totals of both stages)

  /// Reads (all optional): num_inducing, init (kmeans | random_subset), kmeans_iterations, seed,
  /// initial_length_scale, initial_noise_ratio, noise_floor_ratio, warm_start_iterations,
  /// hold_noise, max_iterations, max_evaluations, history, gradient_tolerance,
  /// relative_tolerance.
  static TrainingOptions from_config(const config::Node& node);
};

/// What happened during training.
struct TrainingReport {
  LbfgsStop reason = LbfgsStop::kMaxIterations;  ///< of the last stage that ran
  int iterations = 0;                            ///< accepted optimiser steps (both stages)
  int warm_start_iterations = 0;                 ///< of which in stage 1 (hyperparameters only)
  int evaluations = 0;                           ///< likelihood+gradient evaluations (both stages)
  std::vector<double> log_likelihood;            ///< FITC log p(y) at the start and after each step
  double jitter = 0.0;                           ///< relative jitter of K_M in the final model
};

/// A trained model and its report.
struct TrainingResult {
  Model model;
  TrainingReport report;
};

/// Trains one joint model from `inputs` (N x D raw features, D <= kMaxInputs) and `targets`
/// (N, q_k [rad]). Throws std::invalid_argument on unusable data or options (sizes, non-finite
/// values, M > N or M > kMaxInducing) and std::runtime_error if no factorisable model results.
TrainingResult train(const Eigen::MatrixXd& inputs, const Eigen::VectorXd& targets,
                     const TrainingOptions& options);

/// Initial pseudo-inputs (M x D) from the rows of `inputs` as `options` says (seeded).
Eigen::MatrixXd initial_inducing(const Eigen::MatrixXd& inputs, std::size_t num_inducing,
                                 InducingInit init, int kmeans_iterations, std::uint64_t seed);

}  // namespace exo::spgp
