#include "learning/spgp/lbfgs.hpp"

#include <gtest/gtest.h>

#include <atomic>

#include <cmath>
#include <limits>

namespace exo::spgp {
namespace {

// Extended Rosenbrock: sum over pairs of 100 (x_{2i+1} - x_{2i}^2)^2 + (1 - x_{2i})^2.
double rosenbrock(const Eigen::VectorXd& x, Eigen::VectorXd& g) {
  g.setZero(x.size());
  double f = 0.0;
  for (Eigen::Index i = 0; i + 1 < x.size(); i += 2) {
    const double a = x(i + 1) - x(i) * x(i);
    const double b = 1.0 - x(i);
    f += 100.0 * a * a + b * b;
    g(i) += -400.0 * a * x(i) - 2.0 * b;
    g(i + 1) += 200.0 * a;
  }
  return f;
}

void expect_monotone(const LbfgsResult& r) {
  ASSERT_GE(r.f_history.size(), 2u);
  for (std::size_t k = 1; k < r.f_history.size(); ++k) {
    EXPECT_LT(r.f_history[k], r.f_history[k - 1]) << "iteration " << k;
  }
  EXPECT_EQ(r.f_history.size(), static_cast<std::size_t>(r.iterations) + 1);
}

TEST(Lbfgs, SolvesRosenbrockFromTheClassicStart) {
  Eigen::VectorXd x0(2);
  x0 << -1.2, 1.0;
  LbfgsOptions opt;
  opt.gradient_tolerance = 1e-10;
  opt.relative_tolerance = 0.0;
  const LbfgsResult r = lbfgs_minimize(rosenbrock, x0, opt);
  EXPECT_EQ(r.reason, LbfgsStop::kGradientSmall) << to_string(r.reason);
  EXPECT_NEAR(r.x(0), 1.0, 1e-6);
  EXPECT_NEAR(r.x(1), 1.0, 1e-6);
  EXPECT_LT(r.iterations, 100);
  expect_monotone(r);
}

TEST(Lbfgs, SolvesTwentyDimensionalRosenbrock) {
  Eigen::VectorXd x0(20);
  for (Eigen::Index i = 0; i < 20; ++i) x0(i) = i % 2 == 0 ? -1.2 : 1.0;
  LbfgsOptions opt;
  opt.gradient_tolerance = 1e-10;
  opt.relative_tolerance = 0.0;
  opt.max_iterations = 1000;
  const LbfgsResult r = lbfgs_minimize(rosenbrock, x0, opt);
  EXPECT_LT((r.x - Eigen::VectorXd::Ones(20)).lpNorm<Eigen::Infinity>(), 1e-6);
  expect_monotone(r);
}

TEST(Lbfgs, MinimisesAnIllConditionedQuadratic) {
  // Condition number 1e3; unit quasi-Newton steps make L-BFGS converge superlinearly but not in
  // n steps, so the budget is generous.
  const Eigen::Index n = 20;
  Eigen::VectorXd diag(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    diag(i) = std::pow(10.0, 3.0 * static_cast<double>(i) / static_cast<double>(n - 1));
  }
  const auto f = [&](const Eigen::VectorXd& x, Eigen::VectorXd& g) {
    g = diag.cwiseProduct(x - Eigen::VectorXd::Ones(n));
    return 0.5 * (x - Eigen::VectorXd::Ones(n)).dot(g);
  };
  LbfgsOptions opt;
  opt.gradient_tolerance = 1e-12;
  opt.relative_tolerance = 0.0;
  opt.max_iterations = 1000;
  const LbfgsResult r = lbfgs_minimize(f, Eigen::VectorXd::Zero(n), opt);
  EXPECT_LT((r.x - Eigen::VectorXd::Ones(n)).norm(), 1e-8)
      << to_string(r.reason) << " after " << r.iterations;
  expect_monotone(r);
}

TEST(Lbfgs, StepsBackFromPointsWithoutAFiniteValue) {
  // log barrier: undefined for x <= 0; the unit first step from x = 0.1 overshoots into it.
  const auto f = [](const Eigen::VectorXd& x, Eigen::VectorXd& g) {
    g.resize(1);
    if (x(0) <= 0.0) {
      g(0) = std::numeric_limits<double>::quiet_NaN();
      return std::numeric_limits<double>::infinity();
    }
    g(0) = 1.0 - 1.0 / x(0);
    return x(0) - std::log(x(0));
  };
  Eigen::VectorXd x0(1);
  x0 << 5.0;
  const LbfgsResult r = lbfgs_minimize(f, x0, {});
  EXPECT_NEAR(r.x(0), 1.0, 1e-6);
  expect_monotone(r);
}

TEST(Lbfgs, RespectsTheEvaluationBudget) {
  Eigen::VectorXd x0(2);
  x0 << -1.2, 1.0;
  LbfgsOptions opt;
  opt.max_evaluations = 7;
  opt.gradient_tolerance = 0.0;
  opt.relative_tolerance = 0.0;
  const LbfgsResult r = lbfgs_minimize(rosenbrock, x0, opt);
  EXPECT_EQ(r.evaluations, 7);
  EXPECT_EQ(r.reason, LbfgsStop::kMaxEvaluations);
}

TEST(Lbfgs, ReportsANonFiniteStart) {
  const auto f = [](const Eigen::VectorXd& x, Eigen::VectorXd& g) {
    g = x;
    return std::numeric_limits<double>::quiet_NaN();
  };
  const LbfgsResult r = lbfgs_minimize(f, Eigen::VectorXd::Ones(3), {});
  EXPECT_EQ(r.reason, LbfgsStop::kNotFinite);
  EXPECT_EQ(r.iterations, 0);
}

TEST(Lbfgs, StopsAtTheNextIterationWhenCancelled) {
  // Cancelled after the 5th evaluation: Rosenbrock from the classic start needs about 35.
  std::atomic<bool> cancel{false};
  int evaluations = 0;
  const LbfgsObjective f = [&](const Eigen::VectorXd& x, Eigen::VectorXd& g) {
    if (++evaluations == 5) cancel.store(true);
    return rosenbrock(x, g);
  };
  LbfgsOptions opt;
  opt.cancel = &cancel;
  Eigen::VectorXd x0(2);
  x0 << -1.2, 1.0;
  const LbfgsResult r = lbfgs_minimize(f, x0, opt);
  EXPECT_EQ(r.reason, LbfgsStop::kCancelled);
  EXPECT_LT(r.evaluations, 5 + opt.max_line_search);
  EXPECT_GT((r.x - Eigen::Vector2d(1.0, 1.0)).norm(), 1e-3) << "it ran to the end";
}

}  // namespace
}  // namespace exo::spgp
