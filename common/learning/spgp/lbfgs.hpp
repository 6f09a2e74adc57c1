#pragma once
/// Limited-memory BFGS minimiser with a strong-Wolfe line search (Nocedal & Wright, Numerical
/// Optimization, 2nd ed., Algorithms 7.4, 3.5 and 3.6, cubic interpolation with safeguards).
///
/// Guarantees: every accepted step satisfies the sufficient-decrease (Armijo) condition, so the
/// objective decreases strictly and monotonically over iterations; a point whose value or
/// gradient is not finite is never accepted (the step is shrunk instead). When the line search
/// finds no point satisfying the curvature condition it still accepts its best Armijo point,
/// and the curvature pair is skipped unless s^T y > 0, so the inverse-Hessian model stays
/// positive definite. Used off the real-time path only (allocates).

#include <atomic>
#include <functional>
#include <vector>

#include <Eigen/Core>

namespace exo::spgp {

/// Settings of the minimiser.
struct LbfgsOptions {
  int max_iterations = 200;           ///< accepted steps
  int max_evaluations = 2000;         ///< objective+gradient evaluations in total
  int history = 10;                   ///< curvature pairs kept (m of L-BFGS)
  double gradient_tolerance = 1e-6;   ///< stop when |g|_inf <= tol * max(1, |f|)
  double relative_tolerance = 1e-10;  ///< stop when (f_prev - f) <= tol * max(1, |f|)
  double wolfe_c1 = 1e-4;             ///< sufficient decrease
  double wolfe_c2 = 0.9;              ///< curvature (strong Wolfe)
  int max_line_search = 25;           ///< evaluations per line search
  /// When set and true, the run stops before its next iteration (kCancelled): lets the owner of
  /// a training thread shut down without waiting for a long optimisation. Not owned.
  const std::atomic<bool>* cancel = nullptr;
};

/// Why the minimiser stopped.
enum class LbfgsStop {
  kGradientSmall,
  kNoProgress,  ///< relative decrease below tolerance
  kMaxIterations,
  kMaxEvaluations,
  kLineSearchFailed,  ///< no decrease along the search direction (at a numerical minimum)
  kNotFinite,         ///< the starting point has no finite value/gradient
  kCancelled,         ///< LbfgsOptions::cancel was set
};

/// Result of a run.
struct LbfgsResult {
  Eigen::VectorXd x;    ///< best point (the last accepted)
  double f = 0.0;       ///< objective at x
  int iterations = 0;   ///< accepted steps
  int evaluations = 0;  ///< objective+gradient evaluations
  LbfgsStop reason = LbfgsStop::kMaxIterations;
  std::vector<double> f_history;  ///< f at the start and after each accepted step
};

/// Objective: returns f(x) and writes the gradient into `grad` (sized by the callee).
using LbfgsObjective = std::function<double(const Eigen::VectorXd& x, Eigen::VectorXd& grad)>;

/// Minimises `f` from `x0`. Not real-time.
LbfgsResult lbfgs_minimize(const LbfgsObjective& f, Eigen::VectorXd x0,
                           const LbfgsOptions& options);

/// Name of a stop reason for logs.
const char* to_string(LbfgsStop reason) noexcept;

}  // namespace exo::spgp
