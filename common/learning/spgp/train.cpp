#include "learning/spgp/train.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>

#include "learning/spgp/fitc.hpp"

namespace exo::spgp {

TrainingOptions TrainingOptions::from_config(const config::Node& node) {
  TrainingOptions o;
  o.num_inducing = node.get_or_in<std::size_t>("num_inducing", o.num_inducing, 1, kMaxInducing);
  o.init = node.get_enum_or(
      "init", o.init,
      {{"kmeans", InducingInit::kKMeans}, {"random_subset", InducingInit::kRandomSubset}});
  o.kmeans_iterations = node.get_or_in("kmeans_iterations", o.kmeans_iterations, 0, 1000);
  o.seed = node.get_or<std::uint64_t>("seed", o.seed);
  o.initial_length_scale =
      node.get_or_in("initial_length_scale", o.initial_length_scale, 1e-3, 1e3);
  o.initial_noise_ratio = node.get_or_in("initial_noise_ratio", o.initial_noise_ratio, 1e-6, 1.0);
  o.noise_floor_ratio = node.get_or_in("noise_floor_ratio", o.noise_floor_ratio, 1e-12, 1e-2);
  if (o.noise_floor_ratio >= o.initial_noise_ratio) {
    node.fail("noise_floor_ratio", "must be below initial_noise_ratio");
  }
  o.warm_start_iterations =
      node.get_or_in("warm_start_iterations", o.warm_start_iterations, 0, 100000);
  o.hold_noise = node.get_or("hold_noise", o.hold_noise);
  LbfgsOptions& l = o.optimiser;
  l.max_iterations = node.get_or_in("max_iterations", l.max_iterations, 0, 100000);
  l.max_evaluations = node.get_or_in("max_evaluations", l.max_evaluations, 1, 1000000);
  l.history = node.get_or_in("history", l.history, 1, 100);
  l.gradient_tolerance = node.get_or_in("gradient_tolerance", l.gradient_tolerance, 0.0, 1.0);
  l.relative_tolerance = node.get_or_in("relative_tolerance", l.relative_tolerance, 0.0, 1.0);
  return o;
}

Eigen::MatrixXd initial_inducing(const Eigen::MatrixXd& x, std::size_t num_inducing,
                                 InducingInit init, int kmeans_iterations, std::uint64_t seed) {
  const Eigen::Index n = x.rows();
  const auto m = static_cast<Eigen::Index>(num_inducing);
  if (m < 1 || m > n) throw std::invalid_argument("initial_inducing: need 1 <= M <= N");
  std::mt19937_64 rng(seed);
  Eigen::MatrixXd z(m, x.cols());
  if (init == InducingInit::kRandomSubset) {
    // Partial Fisher-Yates: M distinct rows.
    std::vector<Eigen::Index> idx(static_cast<std::size_t>(n));
    std::iota(idx.begin(), idx.end(), Eigen::Index{0});
    for (Eigen::Index i = 0; i < m; ++i) {
      std::uniform_int_distribution<Eigen::Index> pick(i, n - 1);
      std::swap(idx[static_cast<std::size_t>(i)], idx[static_cast<std::size_t>(pick(rng))]);
      z.row(i) = x.row(idx[static_cast<std::size_t>(i)]);
    }
    return z;
  }
  // k-means++ seeding: each new centre drawn with probability proportional to D^2.
  Eigen::VectorXd d2 = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::infinity());
  std::uniform_int_distribution<Eigen::Index> first(0, n - 1);
  z.row(0) = x.row(first(rng));
  for (Eigen::Index c = 1; c < m; ++c) {
    d2 = d2.cwiseMin((x.rowwise() - z.row(c - 1)).rowwise().squaredNorm());
    const double total = d2.sum();
    Eigen::Index chosen = first(rng);
    if (total > 0.0) {
      std::uniform_real_distribution<double> u(0.0, total);
      double target = u(rng);
      for (Eigen::Index i = 0; i < n; ++i) {
        target -= d2(i);
        if (target <= 0.0) {
          chosen = i;
          break;
        }
      }
    }
    z.row(c) = x.row(chosen);
  }
  // Lloyd iterations; an empty cluster keeps its centre.
  std::vector<Eigen::Index> label(static_cast<std::size_t>(n), 0);
  Eigen::MatrixXd sum(m, x.cols());
  Eigen::VectorXd count(m);
  for (int it = 0; it < kmeans_iterations; ++it) {
    bool changed = false;
    for (Eigen::Index i = 0; i < n; ++i) {
      Eigen::Index best = 0;
      (z.rowwise() - x.row(i)).rowwise().squaredNorm().minCoeff(&best);
      if (best != label[static_cast<std::size_t>(i)]) changed = true;
      label[static_cast<std::size_t>(i)] = best;
    }
    if (!changed && it > 0) break;
    sum.setZero();
    count.setZero();
    for (Eigen::Index i = 0; i < n; ++i) {
      sum.row(label[static_cast<std::size_t>(i)]) += x.row(i);
      count(label[static_cast<std::size_t>(i)]) += 1.0;
    }
    for (Eigen::Index c = 0; c < m; ++c) {
      if (count(c) > 0.0) z.row(c) = sum.row(c) / count(c);
    }
  }
  return z;
}

TrainingResult train(const Eigen::MatrixXd& inputs, const Eigen::VectorXd& targets,
                     const TrainingOptions& options) {
  const Eigen::Index n = inputs.rows();
  const Eigen::Index d = inputs.cols();
  const std::size_t m = options.num_inducing;
  if (d < 1 || d > static_cast<Eigen::Index>(kMaxInputs)) {
    throw std::invalid_argument("spgp::train: input dimension " + std::to_string(d) +
                                " outside 1.." + std::to_string(kMaxInputs));
  }
  if (targets.size() != n) throw std::invalid_argument("spgp::train: inputs/targets length");
  if (m < 1 || m > kMaxInducing || m > static_cast<std::size_t>(n)) {
    throw std::invalid_argument("spgp::train: need 1 <= M <= min(N, " +
                                std::to_string(kMaxInducing) + "), M=" + std::to_string(m) +
                                ", N=" + std::to_string(n));
  }
  if (!inputs.allFinite() || !targets.allFinite()) {
    throw std::invalid_argument("spgp::train: data must be finite");
  }
  if (!(options.noise_floor_ratio > 0.0) ||
      !(options.initial_noise_ratio > options.noise_floor_ratio) ||
      !(options.initial_length_scale > 0.0)) {
    throw std::invalid_argument("spgp::train: bad initial values or noise floor");
  }

  // Normalisation: features to zero mean and unit spread (a constant feature keeps scale 1).
  const Eigen::RowVectorXd mean = inputs.colwise().mean();
  Eigen::RowVectorXd scale =
      ((inputs.rowwise() - mean).colwise().squaredNorm() / static_cast<double>(n)).cwiseSqrt();
  for (Eigen::Index k = 0; k < d; ++k) {
    if (!(scale(k) > 1e-12 * std::max(1.0, std::abs(mean(k))))) scale(k) = 1.0;
  }
  const Eigen::MatrixXd xn = (inputs.rowwise() - mean).array().rowwise() / scale.array();
  const double y_mean = targets.mean();
  const Eigen::VectorXd yc = targets.array() - y_mean;
  const double var_y = std::max(yc.squaredNorm() / static_cast<double>(n), 1e-12);
  const double floor = options.noise_floor_ratio * var_y;

  FitcParameters p0;
  p0.length_scales = Eigen::VectorXd::Constant(d, options.initial_length_scale);
  p0.signal_variance = var_y;
  p0.noise_variance = options.initial_noise_ratio * var_y;
  p0.inducing = initial_inducing(xn, m, options.init, options.kmeans_iterations, options.seed);

  FitcObjective objective(xn, yc, m, floor);
  const auto num_params = static_cast<Eigen::Index>(objective.num_parameters());
  const Eigen::Index noise_index = d + 1;  // log(sigma^2 - floor) in the parameter vector
  // Minimises the negative evidence over the parameters `free_idx` (indices into theta), the
  // others held at their values in `theta`; returns the result with x the full vector.
  const auto optimise = [&](Eigen::VectorXd theta, const std::vector<Eigen::Index>& free_idx,
                            const LbfgsOptions& lopt) {
    const auto k = static_cast<Eigen::Index>(free_idx.size());
    Eigen::VectorXd full = theta;
    Eigen::VectorXd full_grad(num_params);
    const LbfgsObjective f = [&](const Eigen::VectorXd& sub, Eigen::VectorXd& grad) {
      for (Eigen::Index i = 0; i < k; ++i) full(free_idx[static_cast<std::size_t>(i)]) = sub(i);
      const double ll = objective.log_likelihood(full, &full_grad);
      grad.resize(k);
      for (Eigen::Index i = 0; i < k; ++i)
        grad(i) = -full_grad(free_idx[static_cast<std::size_t>(i)]);
      return -ll;
    };
    Eigen::VectorXd sub0(k);
    for (Eigen::Index i = 0; i < k; ++i) sub0(i) = theta(free_idx[static_cast<std::size_t>(i)]);
    LbfgsResult res = lbfgs_minimize(f, std::move(sub0), lopt);
    for (Eigen::Index i = 0; i < k; ++i) theta(free_idx[static_cast<std::size_t>(i)]) = res.x(i);
    res.x = std::move(theta);
    return res;
  };

  Eigen::VectorXd theta = objective.pack(p0);
  TrainingReport report;
  const LbfgsOptions& total = options.optimiser;
  const int stage1_iterations = std::min(options.warm_start_iterations, total.max_iterations);
  bool stop = false;
  if (stage1_iterations > 0) {
    // Stage 1: hyperparameters only, pseudo-inputs held at their initial positions.
    std::vector<Eigen::Index> free_idx(static_cast<std::size_t>(d + 2));
    std::iota(free_idx.begin(), free_idx.end(), Eigen::Index{0});
    LbfgsOptions lopt = total;
    lopt.max_iterations = stage1_iterations;
    LbfgsResult res = optimise(theta, free_idx, lopt);
    theta = std::move(res.x);
    report.reason = res.reason;
    report.iterations = res.iterations;
    report.warm_start_iterations = res.iterations;
    report.evaluations = res.evaluations;
    for (double v : res.f_history) report.log_likelihood.push_back(-v);
    stop = res.reason == LbfgsStop::kNotFinite;
  }
  LbfgsOptions lopt = total;
  lopt.max_iterations = total.max_iterations - report.iterations;
  lopt.max_evaluations = total.max_evaluations - report.evaluations;
  if (!stop &&
      (report.log_likelihood.empty() || (lopt.max_iterations > 0 && lopt.max_evaluations > 0))) {
    // Stage 2 (or the only stage): pseudo-inputs and hyperparameters, the noise held unless
    // `hold_noise` is false.
    std::vector<Eigen::Index> free_idx;
    free_idx.reserve(static_cast<std::size_t>(num_params));
    for (Eigen::Index i = 0; i < num_params; ++i) {
      if (i != noise_index || !options.hold_noise) free_idx.push_back(i);
    }
    LbfgsResult res = optimise(theta, free_idx, lopt);
    theta = std::move(res.x);
    report.reason = res.reason;
    report.iterations += res.iterations;
    report.evaluations += res.evaluations;
    // Its start is stage 1's end (same point and objective): not repeated.
    const std::size_t first = report.log_likelihood.empty() ? 0 : 1;
    for (std::size_t i = first; i < res.f_history.size(); ++i) {
      report.log_likelihood.push_back(-res.f_history[i]);
    }
  }

  TrainingResult out;
  if (Status s = objective.fill_model(theta, out.model); !s.ok()) {
    throw std::runtime_error("spgp::train: " + s.reason);
  }
  out.model.input_mean.assign(mean.data(), mean.data() + d);
  out.model.input_scale.assign(scale.data(), scale.data() + d);
  out.model.output_mean_rad = y_mean;
  if (Status s = out.model.validate(); !s.ok()) {
    throw std::runtime_error("spgp::train: trained model is invalid: " + s.reason);
  }
  out.report = std::move(report);
  out.report.jitter = objective.last_jitter();
  return out;
}

}  // namespace exo::spgp
