#include "learning/spgp/lbfgs.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>

namespace exo::spgp {
namespace {

struct Point {
  double a = 0.0;   // step length
  double f = 0.0;   // phi(a)
  double df = 0.0;  // phi'(a)
  bool finite = true;
};

// Minimiser of the cubic through (a, fa, da) and (b, fb, db), or NaN if it does not exist.
double cubic_min(const Point& p, const Point& q) {
  const double d1 = p.df + q.df - 3.0 * (p.f - q.f) / (p.a - q.a);
  const double disc = d1 * d1 - p.df * q.df;
  if (!(disc >= 0.0)) return std::numeric_limits<double>::quiet_NaN();
  const double d2 = std::copysign(std::sqrt(disc), q.a - p.a);
  const double denom = q.df - p.df + 2.0 * d2;
  if (denom == 0.0) return std::numeric_limits<double>::quiet_NaN();
  return q.a - (q.a - p.a) * (q.df + d2 - d1) / denom;
}

// One line search along d from x (value f0, slope df0 < 0). On success x, f and g hold the
// accepted point and the return is true.
class LineSearch {
 public:
  LineSearch(const LbfgsObjective& fun, const LbfgsOptions& opt, int& evaluations)
      : fun_(fun), opt_(opt), evaluations_(evaluations) {}

  bool run(Eigen::VectorXd& x, double& f, Eigen::VectorXd& g, const Eigen::VectorXd& d,
           double a_init, int max_evals) {
    x0_ = x;
    d_ = d;
    f0_ = f;
    df0_ = g.dot(d);
    best_ = Point{0.0, f0_, df0_, true};
    have_best_ = false;
    budget_ = std::min(opt_.max_line_search, max_evals);

    Point prev{0.0, f0_, df0_, true};
    double a = a_init;
    for (int i = 0; budget_ > 0; ++i) {
      Point cur = eval(a);
      if (!cur.finite) {
        // Outside the function's domain: come back towards the last good point.
        a = prev.a + 0.25 * (a - prev.a);
        if (a - prev.a < 1e-16 * std::max(1.0, prev.a)) break;
        continue;
      }
      if (cur.f > f0_ + opt_.wolfe_c1 * cur.a * df0_ || (i > 0 && cur.f >= prev.f)) {
        zoom(prev, cur);
        break;
      }
      if (std::abs(cur.df) <= -opt_.wolfe_c2 * df0_) break;  // strong Wolfe met
      if (cur.df >= 0.0) {
        zoom(cur, prev);
        break;
      }
      prev = cur;
      a = 2.0 * cur.a;  // extrapolate
    }
    if (!have_best_) return false;
    x = x0_ + best_.a * d_;
    f = best_.f;
    g = best_g_;
    return true;
  }

 private:
  Point eval(double a) {
    --budget_;
    ++evaluations_;
    trial_ = x0_ + a * d_;
    const double fa = fun_(trial_, trial_g_);
    Point p{a, fa, 0.0, std::isfinite(fa) && trial_g_.allFinite()};
    if (p.finite) p.df = trial_g_.dot(d_);
    // Best Armijo point so far: never a point that increases f.
    if (p.finite && p.f <= f0_ + opt_.wolfe_c1 * a * df0_ && p.f < f0_ &&
        (!have_best_ || p.f < best_.f)) {
      best_ = p;
      best_g_ = trial_g_;
      have_best_ = true;
    }
    return p;
  }

  // Nocedal & Wright Algorithm 3.6; lo satisfies Armijo with the lowest value so far.
  void zoom(Point lo, Point hi) {
    while (budget_ > 0) {
      const double left = std::min(lo.a, hi.a);
      const double right = std::max(lo.a, hi.a);
      const double width = right - left;
      if (width <= 1e-16 * std::max(1.0, right)) return;
      double a = hi.finite ? cubic_min(lo, hi) : std::numeric_limits<double>::quiet_NaN();
      // Safeguard: stay inside the middle 80 % of the bracket; bisect otherwise.
      if (!std::isfinite(a) || a < left + 0.1 * width || a > right - 0.1 * width) {
        a = 0.5 * (left + right);
      }
      const Point cur = eval(a);
      if (!cur.finite || cur.f > f0_ + opt_.wolfe_c1 * cur.a * df0_ || cur.f >= lo.f) {
        hi = cur;
        continue;
      }
      if (std::abs(cur.df) <= -opt_.wolfe_c2 * df0_) return;
      if (cur.df * (hi.a - lo.a) >= 0.0) hi = lo;
      lo = cur;
    }
  }

  const LbfgsObjective& fun_;
  const LbfgsOptions& opt_;
  int& evaluations_;
  int budget_ = 0;
  Eigen::VectorXd x0_, d_, trial_, trial_g_, best_g_;
  double f0_ = 0.0, df0_ = 0.0;
  Point best_;
  bool have_best_ = false;
};

}  // namespace

const char* to_string(LbfgsStop reason) noexcept {
  switch (reason) {
    case LbfgsStop::kGradientSmall:
      return "gradient below tolerance";
    case LbfgsStop::kNoProgress:
      return "relative decrease below tolerance";
    case LbfgsStop::kMaxIterations:
      return "maximum iterations";
    case LbfgsStop::kMaxEvaluations:
      return "maximum evaluations";
    case LbfgsStop::kLineSearchFailed:
      return "line search found no decrease";
    case LbfgsStop::kNotFinite:
      return "objective not finite at the start";
    case LbfgsStop::kCancelled:
      return "cancelled";
  }
  return "?";
}

LbfgsResult lbfgs_minimize(const LbfgsObjective& fun, Eigen::VectorXd x0, const LbfgsOptions& opt) {
  LbfgsResult res;
  res.x = std::move(x0);
  Eigen::VectorXd g(res.x.size());
  res.f = fun(res.x, g);
  res.evaluations = 1;
  res.f_history.push_back(res.f);
  if (!std::isfinite(res.f) || !g.allFinite()) {
    res.reason = LbfgsStop::kNotFinite;
    return res;
  }
  const auto converged = [&](const Eigen::VectorXd& grad, double f) {
    return grad.lpNorm<Eigen::Infinity>() <= opt.gradient_tolerance * std::max(1.0, std::abs(f));
  };
  if (converged(g, res.f)) {
    res.reason = LbfgsStop::kGradientSmall;
    return res;
  }

  std::deque<Eigen::VectorXd> s_hist, y_hist;
  std::deque<double> rho_hist;
  std::vector<double> alpha(static_cast<std::size_t>(std::max(1, opt.history)));
  Eigen::VectorXd d(res.x.size());
  LineSearch search(fun, opt, res.evaluations);

  while (true) {
    if (opt.cancel != nullptr && opt.cancel->load(std::memory_order_relaxed)) {
      res.reason = LbfgsStop::kCancelled;
      return res;
    }
    if (res.iterations >= opt.max_iterations) {
      res.reason = LbfgsStop::kMaxIterations;
      return res;
    }
    if (res.evaluations >= opt.max_evaluations) {
      res.reason = LbfgsStop::kMaxEvaluations;
      return res;
    }
    // Two-loop recursion: d = -H g.
    d = -g;
    const std::size_t k = s_hist.size();
    for (std::size_t i = k; i-- > 0;) {
      alpha[i] = rho_hist[i] * s_hist[i].dot(d);
      d -= alpha[i] * y_hist[i];
    }
    double a_init = 1.0;
    if (k > 0) {
      d *= s_hist.back().dot(y_hist.back()) / y_hist.back().squaredNorm();
    } else {
      // First step: unit length in x, since the gradient's scale is unknown.
      a_init = std::min(1.0, 1.0 / g.norm());
    }
    for (std::size_t i = 0; i < k; ++i) {
      const double b = rho_hist[i] * y_hist[i].dot(d);
      d += (alpha[i] - b) * s_hist[i];
    }
    if (!(g.dot(d) < 0.0)) {
      // Not a descent direction (rounding in a flat region): restart from steepest descent.
      s_hist.clear();
      y_hist.clear();
      rho_hist.clear();
      d = -g;
      a_init = std::min(1.0, 1.0 / g.norm());
    }

    const Eigen::VectorXd x_old = res.x;
    const Eigen::VectorXd g_old = g;
    const double f_old = res.f;
    if (!search.run(res.x, res.f, g, d, a_init, opt.max_evaluations - res.evaluations)) {
      if (!s_hist.empty()) {
        // The quasi-Newton model may be stale: one more try along the gradient.
        s_hist.clear();
        y_hist.clear();
        rho_hist.clear();
        continue;
      }
      res.reason = res.evaluations >= opt.max_evaluations ? LbfgsStop::kMaxEvaluations
                                                          : LbfgsStop::kLineSearchFailed;
      return res;
    }
    ++res.iterations;
    res.f_history.push_back(res.f);

    const Eigen::VectorXd s = res.x - x_old;
    const Eigen::VectorXd y = g - g_old;
    const double sy = s.dot(y);
    if (sy > 1e-12 * s.norm() * y.norm()) {
      s_hist.push_back(s);
      y_hist.push_back(y);
      rho_hist.push_back(1.0 / sy);
      if (static_cast<int>(s_hist.size()) > std::max(1, opt.history)) {
        s_hist.pop_front();
        y_hist.pop_front();
        rho_hist.pop_front();
      }
    }
    if (converged(g, res.f)) {
      res.reason = LbfgsStop::kGradientSmall;
      return res;
    }
    if (f_old - res.f <= opt.relative_tolerance * std::max(1.0, std::abs(res.f))) {
      res.reason = LbfgsStop::kNoProgress;
      return res;
    }
  }
}

}  // namespace exo::spgp
