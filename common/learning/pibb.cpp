#include <Eigen/Eigenvalues>
#include <algorithm>

#include "learning/path_integral.hpp"
#include "learning/updaters.hpp"

namespace exo::learning {

SearchState PibbUpdater::initial_state(const Distribution& distribution) const {
  SearchState s = Updater::initial_state(distribution);
  s.adaptation.C = distribution.A * distribution.A.transpose();
  s.adaptation.scale = distribution.sigma * s.adaptation.C.diagonal().cwiseSqrt();
  for (Eigen::Index i = 0; i < s.adaptation.scale.size(); ++i) {
    if (!(s.adaptation.scale[i] > 0.0)) s.adaptation.scale[i] = 1.0;
  }
  return s;
}

SearchState PibbUpdater::update(const SearchState& current, const Batch& batch,
                                UpdateReport* report) const {
  const Eigen::Index n = current.distribution.dim();
  validate_batch(batch, n, false);
  // PI^BB is black-box: one probability per rollout from its total cost, no time structure.
  const Pi2MeanUpdate step =
      pi2_mean_update(current.distribution.mean, batch, TimeBasis{}, Eigen::VectorXd{}, params_.h);
  const Eigen::VectorXd p = step.probabilities.col(0);

  // Reward-weighted covariance around the old mean (as CMA-ES's rank-mu term), in parameter
  // units.
  Eigen::MatrixXd weighted = Eigen::MatrixXd::Zero(n, n);
  for (std::size_t k = 0; k < batch.rollouts.size(); ++k) {
    const Eigen::VectorXd eps = batch.rollouts[k].theta - current.distribution.mean;
    weighted.noalias() += p[static_cast<Eigen::Index>(k)] * eps * eps.transpose();
  }
  const double s2 = current.distribution.sigma * current.distribution.sigma;
  const Eigen::MatrixXd old_cov = s2 * current.adaptation.C;
  const Eigen::MatrixXd cov =
      (1.0 - params_.pibb_learning_rate) * old_cov + params_.pibb_learning_rate * weighted;

  // The eigenvalue floor (against premature collapse, as dmpbbo) acts on the covariance
  // expressed in the initial distribution's per-parameter scale, not on the raw covariance: the
  // parameters have different units (rad for shape weights, N m/rad for gains), and a floor at
  // 1 % of the largest raw eigenvalue (a gain's variance, ~100 (N m/rad)^2) raised every shape
  // weight's variance from 4e-4 rad^2 to ~1 rad^2 and compounded from update to update
  // (measured in the one-knee experiment: exploration x10^5 in three updates, interaction force
  // x8; docs/learning.md). In the initial scale the floor means the same whatever the units;
  // on an isotropic start it is the raw floor as before.
  const Eigen::VectorXd& d = current.adaptation.scale;
  const Eigen::VectorXd d_inv = d.cwiseInverse();
  // D^-1 cov D^-1 with D = diag(scale), symmetrised against rounding.
  Eigen::MatrixXd scaled = d_inv.asDiagonal() * cov * d_inv.asDiagonal();
  scaled = 0.5 * (scaled + scaled.transpose());

  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(scaled);
  SearchState next = current;
  next.distribution.mean += step.delta;
  next.adaptation.updates += 1;
  bool kept = false;
  if (eig.info() == Eigen::Success && eig.eigenvalues().maxCoeff() > 0.0) {
    const double top = eig.eigenvalues().maxCoeff();
    const double floor = std::max(params_.pibb_min_eigen_ratio * top, top * 1e-14);
    const Eigen::VectorXd lambda = eig.eigenvalues().cwiseMax(floor);
    // cov' = D B Lambda B^T D; A = D B sqrt(Lambda) / sigma so that sigma^2 A A^T = cov'.
    const Eigen::MatrixXd DB = d.asDiagonal() * eig.eigenvectors();
    const double sigma = current.distribution.sigma;
    next.distribution.A = DB * (lambda.cwiseSqrt() / sigma).asDiagonal();
    next.distribution.A_inv = (sigma * lambda.cwiseSqrt().cwiseInverse()).asDiagonal() *
                              eig.eigenvectors().transpose() * d_inv.asDiagonal();
    next.adaptation.C = DB * (lambda / s2).asDiagonal() * DB.transpose();
  } else {
    kept = true;  // a degenerate estimate (all weight on the old mean): keep exploring as before
  }
  if (report != nullptr) {
    *report = UpdateReport{};
    report->mu_eff = effective_sample_size(p);
    report->mean_shift = step.delta.norm();
    report->covariance_kept = kept;
  }
  return next;
}

}  // namespace exo::learning
