#include "learning/updaters.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "learning/learner.hpp"
#include "learning/rng.hpp"
#include "learning/task.hpp"
#include "test_tasks.hpp"

namespace exo::learning {
namespace {

struct ConvergenceCase {
  Algorithm algorithm;
  double sigma;          // initial step size
  double required;       // f(final mean) must be below this
  std::uint64_t budget;  // evaluations
};

class Converges : public ::testing::TestWithParam<ConvergenceCase> {};

// Every updater, from f = sum (i+1)(x_i - 1)^2 = 6 * 7 / 2 * 9 = 189 at x = -2 in 6 dimensions,
// reaches the required value on this convex quadratic. PI^2 keeps its exploration fixed, so it
// can only get as close as sigma allows; the adaptive ones must get close to the optimum.
TEST_P(Converges, OnAConvexQuadratic) {
  const ConvergenceCase& c = GetParam();
  const Eigen::Index n = 6;
  Learner learner(c.algorithm, LearnerOptions{}, ParameterBounds::unbounded(n),
                  Distribution::isotropic(Eigen::VectorXd::Constant(n, -2.0), c.sigma), 3);
  testing::QuadraticTask task;
  RunLimits limits;
  limits.max_evaluations = c.budget;
  limits.target = 0.0;  // run the whole budget
  const double start = testing::QuadraticTask::value(learner.distribution().mean);
  const RunResult r = run_optimization(task, learner, limits);
  const double end = testing::QuadraticTask::value(learner.distribution().mean);
  EXPECT_GT(start, 100.0);
  EXPECT_LT(end, c.required) << algorithm_name(c.algorithm) << " after " << r.updates
                             << " updates, sigma " << learner.distribution().sigma;
}

INSTANTIATE_TEST_SUITE_P(
    Learning, Converges,
    ::testing::Values(ConvergenceCase{Algorithm::kPi2, 0.05, 0.05, 20000},
                      ConvergenceCase{Algorithm::kPibb, 1.0, 1e-3, 20000},
                      ConvergenceCase{Algorithm::kPi2CmaesFull, 1.0, 1e-8, 20000},
                      ConvergenceCase{Algorithm::kEfficientPi2Cmaes, 1.0, 1e-8, 20000},
                      ConvergenceCase{Algorithm::kCmaes, 1.0, 1e-8, 20000}),
    [](const ::testing::TestParamInfo<ConvergenceCase>& param_info) {
      return std::string(algorithm_name(param_info.param.algorithm));
    });

// PI^2 with its time structure (per-step cost-to-go, projections, time averaging) learns a
// trajectory.
TEST(Pi2, LearnsATrajectoryWithPerStepCosts) {
  const Eigen::Index steps = 40;
  const Eigen::Index nb = 8;
  testing::TrackingTask task(steps, nb);
  LearnerOptions options;
  options.updater.basis.blocks.push_back(BasisBlock{0, task.basis()});
  options.updater.control_weights = Eigen::VectorXd::Constant(nb, 1e-4);
  Learner learner(Algorithm::kPi2, options, ParameterBounds::unbounded(nb),
                  Distribution::isotropic(Eigen::VectorXd::Zero(nb), 0.1), 5);
  const double start = task.perform(learner.distribution().mean).total_cost;
  RunLimits limits;
  limits.max_evaluations = 3000;
  limits.target = 0.0;
  (void)run_optimization(task, learner, limits);
  const double end = task.perform(learner.distribution().mean).total_cost;
  EXPECT_LT(end, 0.05 * start) << "start " << start << " end " << end;
}

TEST(Updaters, RejectMalformedBatches) {
  for (Algorithm a : kAllAlgorithms) {
    const auto u = make_updater(a, UpdaterParams{}, 3);
    const SearchState s = u->initial_state(Distribution::isotropic(Eigen::VectorXd::Zero(3), 1.0));
    std::vector<Rollout> wrong_size(4,
                                    Rollout{Eigen::VectorXd::Zero(2), CostBreakdown::scalar(1.0)});
    EXPECT_THROW((void)u->update(s, Batch{wrong_size, wrong_size.size(), 1.0}),
                 std::invalid_argument)
        << algorithm_name(a);
    std::vector<Rollout> nan_cost(
        4, Rollout{Eigen::VectorXd::Zero(3), CostBreakdown::scalar(std::nan(""))});
    EXPECT_THROW((void)u->update(s, Batch{nan_cost, nan_cost.size(), 1.0}), std::invalid_argument)
        << algorithm_name(a);
  }
}

// PI^BB's covariance does not depend on the units of the parameters: scaling one coordinate
// by 1000 (rad -> mrad, or a gain next to shape weights) scales its row and column of the
// covariance by 1000 and leaves the other coordinates' exploration unchanged. (Its eigenvalue
// floor once acted on the raw covariance and inflated the small-unit coordinates.)
TEST(Pibb, CovarianceUpdateIsIndependentOfTheParametersUnits) {
  const Eigen::Index n = 4;
  UpdaterParams params;
  const auto u = make_updater(Algorithm::kPibb, params, n);
  const Eigen::Vector4d scale(1.0, 1.0, 1.0, 1000.0);
  Eigen::VectorXd std0(n);
  std0 << 0.02, 0.02, 0.02, 10.0;  // three shape weights and a gain
  Distribution d;
  d.mean = Eigen::VectorXd::Zero(n);
  d.sigma = 1.0;
  d.A = std0.asDiagonal();
  d.A_inv = std0.cwiseInverse().asDiagonal();
  Distribution ds = d;
  ds.A = (scale.cwiseProduct(std0)).asDiagonal();
  ds.A_inv = (scale.cwiseProduct(std0)).cwiseInverse().asDiagonal();
  Rng rng(5);
  std::vector<Rollout> batch, scaled;
  for (int k = 0; k < 10; ++k) {
    Eigen::VectorXd z(n);
    for (Eigen::Index i = 0; i < n; ++i) z[i] = rng.normal();
    const Eigen::VectorXd theta = std0.cwiseProduct(z);
    const double cost = theta.head(3).squaredNorm() / 4e-4 + theta[3] * theta[3] / 100.0;
    batch.push_back(Rollout{theta, CostBreakdown::scalar(cost)});
    scaled.push_back(Rollout{scale.cwiseProduct(theta), CostBreakdown::scalar(cost)});
  }
  const SearchState a = u->update(u->initial_state(d), Batch{batch, batch.size(), 1.0});
  const SearchState b = u->update(u->initial_state(ds), Batch{scaled, scaled.size(), 1.0});
  const Eigen::MatrixXd ca = a.distribution.A * a.distribution.A.transpose();
  const Eigen::MatrixXd cb = b.distribution.A * b.distribution.A.transpose();
  const Eigen::MatrixXd back =
      scale.cwiseInverse().asDiagonal() * cb * scale.cwiseInverse().asDiagonal();
  EXPECT_LT((ca - back).norm(), 1e-9 * ca.norm());
  // The shape weights' exploration stays at their own scale (4e-4 rad^2 initially), not the
  // gain's.
  for (Eigen::Index i = 0; i < 3; ++i) EXPECT_LT(ca(i, i), 1e-2) << i;
  EXPECT_LT((a.distribution.A * a.distribution.A_inv - Eigen::MatrixXd::Identity(n, n)).norm(),
            1e-9);
}

TEST(Learner, ReusesTheBestRolloutsOfThePreviousUpdate) {
  LearnerOptions options;
  options.rollouts_per_update = 6;
  options.reuse = 3;
  Learner learner(Algorithm::kPibb, options, ParameterBounds::unbounded(2),
                  Distribution::isotropic(Eigen::VectorXd::Constant(2, 1.0), 0.5), 2);
  testing::QuadraticTask task;
  std::vector<double> costs;
  for (int i = 0; i < 6; ++i) {
    const auto p = learner.propose();
    ASSERT_TRUE(p.has_value());
    const CostBreakdown c = task.perform(p->theta);
    costs.push_back(c.total_cost);
    (void)learner.tell(p->id, c);
  }
  ASSERT_EQ(learner.updates(), 1U);
  ASSERT_EQ(learner.state().reused.size(), 3U);
  std::sort(costs.begin(), costs.end());
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(learner.state().reused[i].cost.total_cost, costs[i]);
  }
}

TEST(Learner, DiscardsUnknownIdsAndRetriesBadCosts) {
  Learner learner(Algorithm::kEfficientPi2Cmaes, LearnerOptions{}, ParameterBounds::unbounded(2),
                  Distribution::isotropic(Eigen::VectorXd::Zero(2), 1.0), 1);
  const auto mean = learner.propose();
  ASSERT_TRUE(mean.has_value());
  EXPECT_FALSE(mean->exploring);  // the success rule needs the mean's cost first
  EXPECT_EQ(learner.tell(mean->id + 1000, CostBreakdown::scalar(1.0)), TellStatus::kUnknownId);
  EXPECT_EQ(learner.tell(mean->id, CostBreakdown::scalar(std::nan(""))), TellStatus::kBadCost);
  EXPECT_EQ(learner.state().discarded, 2U);
  const auto again = learner.propose();
  ASSERT_TRUE(again.has_value());
  EXPECT_FALSE(again->exploring);  // the lost mean rollout is proposed again
  EXPECT_NE(again->id, mean->id);
}

}  // namespace
}  // namespace exo::learning
