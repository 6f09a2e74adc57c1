#pragma once
// Trains the SPGP and a full GP (exact_gp.hpp: same kernel, its own fitted hyperparameters,
// the SPGP's input normalisation) on the same data and returns the test RMSEs of both.
// Shared by train_test.cpp (synthetic data) and sim_data_test.cpp (simulator data).

#include <gtest/gtest.h>

#include <cmath>
#include <span>

#include "exact_gp.hpp"
#include "learning/spgp/predictor.hpp"
#include "learning/spgp/train.hpp"

namespace exo::spgp::testing {

inline double rms(const Eigen::VectorXd& e) {
  return std::sqrt(e.squaredNorm() / static_cast<double>(e.size()));
}

struct Comparison {
  double spgp_rmse = 0.0, gp_rmse = 0.0;                      // against the noisy test targets
  double spgp_rmse_truth = 0.0, gp_rmse_truth = 0.0;          // against f_test (0 when not given)
  double spgp_noise_variance = 0.0, gp_noise_variance = 0.0;  // learned sigma^2
};

/// `f_test`: noise-free truth of the test targets, or nullptr. `opt`: the SPGP's training.
inline Comparison compare_with_exact_gp(const Eigen::MatrixXd& x_train,
                                        const Eigen::VectorXd& y_train,
                                        const Eigen::MatrixXd& x_test,
                                        const Eigen::VectorXd& y_test,
                                        const Eigen::VectorXd* f_test, const TrainingOptions& opt) {
  const TrainingResult r = train(x_train, y_train, opt);
  Predictor pred;
  EXPECT_TRUE(pred.load(r.model).ok());

  const Model& mod = r.model;
  const Eigen::Index d = x_train.cols();
  Eigen::RowVectorXd mean(d), scale(d);
  for (Eigen::Index k = 0; k < d; ++k) {
    mean(k) = mod.input_mean[static_cast<std::size_t>(k)];
    scale(k) = mod.input_scale[static_cast<std::size_t>(k)];
  }
  const Eigen::MatrixXd xn = (x_train.rowwise() - mean).array().rowwise() / scale.array();
  const double y_mean = y_train.mean();
  ExactGp gp(xn, y_train.array() - y_mean);
  const double var_y = (y_train.array() - y_mean).square().mean();
  Eigen::VectorXd theta0(d + 2);
  theta0.head(d).setZero();
  theta0(d) = std::log(var_y);
  theta0(d + 1) = std::log(0.01 * var_y);
  gp.fit(theta0);

  const Eigen::Index n = x_test.rows();
  Eigen::VectorXd e_spgp(n), e_gp(n), t_spgp(n), t_gp(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::RowVectorXd x = x_test.row(i);
    const double mu =
        pred.predict(std::span<const double>(x.data(), static_cast<std::size_t>(d))).mean;
    const double mu_gp = y_mean + gp.predict_mean((x - mean).array() / scale.array());
    e_spgp(i) = mu - y_test(i);
    e_gp(i) = mu_gp - y_test(i);
    t_spgp(i) = f_test != nullptr ? mu - (*f_test)(i) : 0.0;
    t_gp(i) = f_test != nullptr ? mu_gp - (*f_test)(i) : 0.0;
  }
  return {rms(e_spgp), rms(e_gp), rms(t_spgp), rms(t_gp), mod.noise_variance, gp.noise_variance()};
}

/// The default training with M pseudo-inputs and at most `max_iterations` steps.
inline Comparison compare_with_exact_gp(const Eigen::MatrixXd& x_train,
                                        const Eigen::VectorXd& y_train,
                                        const Eigen::MatrixXd& x_test,
                                        const Eigen::VectorXd& y_test,
                                        const Eigen::VectorXd* f_test, std::size_t m,
                                        int max_iterations = 300) {
  TrainingOptions opt;
  opt.num_inducing = m;
  opt.optimiser.max_iterations = max_iterations;
  return compare_with_exact_gp(x_train, y_train, x_test, y_test, f_test, opt);
}

inline void record(const Comparison& c) {
  ::testing::Test::RecordProperty("spgp_rmse", std::to_string(c.spgp_rmse));
  ::testing::Test::RecordProperty("gp_rmse", std::to_string(c.gp_rmse));
  ::testing::Test::RecordProperty("spgp_rmse_vs_truth", std::to_string(c.spgp_rmse_truth));
  ::testing::Test::RecordProperty("gp_rmse_vs_truth", std::to_string(c.gp_rmse_truth));
  ::testing::Test::RecordProperty("spgp_noise_variance", std::to_string(c.spgp_noise_variance));
  ::testing::Test::RecordProperty("gp_noise_variance", std::to_string(c.gp_noise_variance));
}

}  // namespace exo::spgp::testing
