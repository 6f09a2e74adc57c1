#include "learning/spgp/train.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "gp_comparison.hpp"
#include "learning/spgp/predictor.hpp"

namespace exo::spgp {
namespace {

struct Problem {
  Eigen::MatrixXd x_train, x_test;
  Eigen::VectorXd y_train, y_test, f_test;  // f: noise-free truth
};

// 1-D: y = sin(3x) + 0.3 x^2 + noise on x in [-3, 3].
Problem one_d(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  std::normal_distribution<double> noise(0.0, 0.1);
  const auto f = [](double x) { return std::sin(3.0 * x) + 0.3 * x * x; };
  Problem p;
  p.x_train.resize(400, 1);
  p.y_train.resize(400);
  for (Eigen::Index i = 0; i < 400; ++i) {
    p.x_train(i, 0) = u(rng);
    p.y_train(i) = f(p.x_train(i, 0)) + noise(rng);
  }
  p.x_test.resize(1000, 1);
  p.y_test.resize(1000);
  p.f_test.resize(1000);
  for (Eigen::Index i = 0; i < 1000; ++i) {
    p.x_test(i, 0) = u(rng);
    p.f_test(i) = f(p.x_test(i, 0));
    p.y_test(i) = p.f_test(i) + noise(rng);
  }
  return p;
}

// Shaped like the simulator's data: the pilot's next angle q_k from the previous angle
// q_{k-1} (a hip-like swing) and the cuff force F through a smooth nonlinear map plus noise.
Problem simulator_like(unsigned seed, Eigen::Index n_train) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * 3.14159265358979323846);
  std::normal_distribution<double> g(0.0, 1.0);
  const auto sample = [&](Eigen::Index n, Eigen::MatrixXd& x, Eigen::VectorXd& y,
                          Eigen::VectorXd* f) {
    x.resize(n, 2);
    y.resize(n);
    if (f != nullptr) f->resize(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      const double s = phase(rng);
      const double q_prev = 0.35 * std::sin(s) + 0.2 + 0.02 * g(rng);  // [rad]
      const double force = 40.0 * std::sin(s + 1.0) + 10.0 * g(rng);   // [N]
      const double q_next = q_prev + 0.08 * std::tanh(force / 20.0) + 0.03 * std::sin(4.0 * q_prev);
      x(i, 0) = q_prev;
      x(i, 1) = force;
      y(i) = q_next + 0.005 * g(rng);
      if (f != nullptr) (*f)(i) = q_next;
    }
  };
  Problem p;
  sample(n_train, p.x_train, p.y_train, nullptr);
  sample(1000, p.x_test, p.y_test, &p.f_test);
  return p;
}

using testing::Comparison;
using testing::record;

Comparison compare(const Problem& p, std::size_t m) {
  return testing::compare_with_exact_gp(p.x_train, p.y_train, p.x_test, p.y_test, &p.f_test, m);
}

TEST(SpgpTraining, OneDimensionalRmseWithinTenPercentOfExactGp) {
  const Comparison c = compare(one_d(1), 20);
  record(c);
  EXPECT_LT(c.spgp_rmse, 1.10 * c.gp_rmse);
  EXPECT_LT(c.gp_rmse, 0.12);  // noise is 0.1: the exact GP itself fits
}

TEST(SpgpTraining, SimulatorLikeRmseWithinTenPercentOfExactGp) {
  const Comparison c = compare(simulator_like(2, 400), 30);
  record(c);
  EXPECT_LT(c.spgp_rmse, 1.10 * c.gp_rmse);
  EXPECT_LT(c.gp_rmse, 0.0065);  // noise is 0.005 rad
}

TEST(SpgpTraining, LikelihoodIncreasesMonotonicallyOverIterations) {
  const Problem p = simulator_like(3, 600);
  TrainingOptions opt;
  opt.num_inducing = 25;
  const TrainingResult r = train(p.x_train, p.y_train, opt);
  const std::vector<double>& ll = r.report.log_likelihood;
  ASSERT_GE(ll.size(), 10u);
  for (std::size_t k = 1; k < ll.size(); ++k) EXPECT_GT(ll[k], ll[k - 1]) << "iteration " << k;
  EXPECT_GT(ll.back() - ll.front(), 100.0);
  EXPECT_EQ(static_cast<int>(ll.size()), r.report.iterations + 1);
}

// The default training estimates sigma^2 with the pseudo-inputs held (stage 1) and keeps it
// there while the pseudo-inputs move (stage 2): the estimate is close to the true noise. (Why
// not jointly: docs/spgp.md, "Noise variance"; the knee test in sim_data_test.cpp.)
TEST(SpgpTraining, WarmStartKeepsTheNoiseVarianceNearTheTrueNoise) {
  const Problem p = one_d(8);  // noise variance 0.01
  TrainingOptions opt;
  opt.num_inducing = 20;
  const TrainingResult r = train(p.x_train, p.y_train, opt);
  EXPECT_GT(r.report.warm_start_iterations, 0);
  EXPECT_LT(r.report.warm_start_iterations, r.report.iterations);
  EXPECT_GT(r.model.noise_variance, 0.5 * 0.01);
  EXPECT_LT(r.model.noise_variance, 2.0 * 0.01);
}

TEST(SpgpTraining, EvaluationBudgetIsExactAcrossBothStages) {
  const Problem p = simulator_like(9, 500);
  TrainingOptions opt;
  opt.num_inducing = 20;
  opt.warm_start_iterations = 3;
  opt.optimiser.max_iterations = 1000000;
  opt.optimiser.max_evaluations = 12;
  opt.optimiser.gradient_tolerance = 0.0;
  opt.optimiser.relative_tolerance = 0.0;
  const TrainingResult r = train(p.x_train, p.y_train, opt);
  EXPECT_EQ(r.report.evaluations, 12);
  EXPECT_EQ(r.report.warm_start_iterations, 3);
  EXPECT_GT(r.report.iterations, 3);
  EXPECT_EQ(static_cast<int>(r.report.log_likelihood.size()), r.report.iterations + 1);
}

TEST(SpgpTraining, PredictiveVarianceGrowsAwayFromTheData) {
  const Problem p = one_d(4);  // data in [-3, 3]
  TrainingOptions opt;
  opt.num_inducing = 15;
  const TrainingResult r = train(p.x_train, p.y_train, opt);
  Predictor pred;
  ASSERT_TRUE(pred.load(r.model).ok());
  const auto var = [&](double x) { return pred.predict(std::span<const double>(&x, 1)).variance; };
  double previous = var(3.0);
  for (double x : {3.5, 4.0, 5.0, 6.0, 8.0}) {
    const double v = var(x);
    EXPECT_GT(v, previous) << "x=" << x;
    previous = v;
  }
  for (double x : {-3.5, -5.0, -8.0}) EXPECT_GT(var(x), 2.0 * var(0.0)) << "x=" << x;
  // Far away it reverts to the prior: signal plus noise variance.
  EXPECT_NEAR(var(50.0), r.model.signal_variance + r.model.noise_variance, 1e-9);
  // Inside the data it is close to the noise.
  EXPECT_LT(var(0.0), 2.0 * r.model.noise_variance);
}

TEST(SpgpTraining, IsDeterministicForASeed) {
  const Problem p = one_d(5);
  TrainingOptions opt;
  opt.num_inducing = 10;
  opt.optimiser.max_iterations = 20;
  const Model a = train(p.x_train, p.y_train, opt).model;
  const Model b = train(p.x_train, p.y_train, opt).model;
  EXPECT_TRUE(a.identical_to(b));
  opt.seed = 2;
  opt.init = InducingInit::kRandomSubset;
  const Model c = train(p.x_train, p.y_train, opt).model;
  EXPECT_FALSE(a.identical_to(c));
}

TEST(SpgpTraining, RejectsUnusableData) {
  const Problem p = one_d(6);
  TrainingOptions opt;
  opt.num_inducing = 500;  // > N
  EXPECT_THROW(train(p.x_train, p.y_train, opt), std::invalid_argument);
  opt.num_inducing = kMaxInducing + 1;
  EXPECT_THROW(train(p.x_train, p.y_train, opt), std::invalid_argument);
  opt.num_inducing = 10;
  Eigen::MatrixXd x = p.x_train;
  x(3, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(train(x, p.y_train, opt), std::invalid_argument);
  EXPECT_THROW(train(Eigen::MatrixXd::Zero(400, 5), p.y_train, opt), std::invalid_argument);
}

TEST(SpgpTraining, KMeansStartsPseudoInputsInsideTheData) {
  const Problem p = simulator_like(7, 500);
  const Eigen::MatrixXd z = initial_inducing(p.x_train, 20, InducingInit::kKMeans, 15, 1);
  ASSERT_EQ(z.rows(), 20);
  for (Eigen::Index k = 0; k < 2; ++k) {
    EXPECT_GE(z.col(k).minCoeff(), p.x_train.col(k).minCoeff());
    EXPECT_LE(z.col(k).maxCoeff(), p.x_train.col(k).maxCoeff());
  }
  // Distinct centres.
  for (Eigen::Index i = 0; i < 20; ++i) {
    for (Eigen::Index j = i + 1; j < 20; ++j) EXPECT_GT((z.row(i) - z.row(j)).norm(), 0.0);
  }
  const Eigen::MatrixXd s = initial_inducing(p.x_train, 20, InducingInit::kRandomSubset, 0, 1);
  for (Eigen::Index i = 0; i < 20; ++i) {
    bool found = false;
    for (Eigen::Index j = 0; j < p.x_train.rows() && !found; ++j) {
      found = (p.x_train.row(j) - s.row(i)).norm() == 0.0;
    }
    EXPECT_TRUE(found);
  }
}

TEST(SpgpTraining, OptionsFromConfig) {
  auto doc = config::Document::from_string(
      "num_inducing: 40\ninit: random_subset\nseed: 9\nmax_iterations: 50\n"
      "warm_start_iterations: 7\nhold_noise: false\n",
      "spgp.yaml");
  const TrainingOptions o = TrainingOptions::from_config(doc.root());
  doc.finish();
  EXPECT_EQ(o.num_inducing, 40u);
  EXPECT_EQ(o.init, InducingInit::kRandomSubset);
  EXPECT_EQ(o.seed, 9u);
  EXPECT_EQ(o.optimiser.max_iterations, 50);
  EXPECT_EQ(o.warm_start_iterations, 7);
  EXPECT_FALSE(o.hold_noise);
  EXPECT_EQ(TrainingOptions{}.warm_start_iterations, 100);
  EXPECT_TRUE(TrainingOptions{}.hold_noise);
  auto bad = config::Document::from_string("num_inducing: 101\n", "spgp.yaml");
  EXPECT_THROW(TrainingOptions::from_config(bad.root()), config::ConfigError);
}

}  // namespace
}  // namespace exo::spgp
