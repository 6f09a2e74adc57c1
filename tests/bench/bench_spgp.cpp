// SPGP benchmarks.
//  * Training: train() at M = 50 on simulator-shaped data (q_k from q_{k-1} and a cuff force),
//    N = 2,000 ... 32,000, with a fixed budget of likelihood+gradient evaluations (tolerances
//    off; 3 warm-start iterations, the rest in stage 2), so every N does the same optimiser
//    work; the growth exponent in N is the slope of a least-squares line through
//    (log N, log t). FITC is O(N M^2), so it should be about 1.
//  * Prediction: Predictor::predict (mean and variance) per sample at M = 20, 50, 100, and the
//    four joints of one 1 kHz cycle at M = 50 (target: well under 20 us).
// The final lines "summary: ..." give the figures. Runs in well under two minutes.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "learning/spgp/predictor.hpp"
#include "learning/spgp/train.hpp"

namespace {

using exo::spgp::Model;
using exo::spgp::Predictor;
using exo::spgp::TrainingOptions;

constexpr int kTrainEvaluations = 10;
constexpr std::size_t kTrainInducing = 50;
constexpr std::array<long, 5> kTrainSizes = {2000, 4000, 8000, 16000, 32000};
constexpr std::array<long, 3> kPredictInducing = {20, 50, 100};

struct Data {
  Eigen::MatrixXd x;
  Eigen::VectorXd y;
};

// Simulator-shaped samples: a hip-like swing q_{k-1}, a cuff force F, q_k = g(q_{k-1}, F) + noise.
Data make_data(Eigen::Index n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> phase(0.0, 6.283185307179586);
  std::normal_distribution<double> g(0.0, 1.0);
  Data d{Eigen::MatrixXd(n, 2), Eigen::VectorXd(n)};
  for (Eigen::Index i = 0; i < n; ++i) {
    const double s = phase(rng);
    const double q = 0.35 * std::sin(s) + 0.2 + 0.02 * g(rng);
    const double f = 40.0 * std::sin(s + 1.0) + 10.0 * g(rng);
    d.x(i, 0) = q;
    d.x(i, 1) = f;
    d.y(i) = q + 0.08 * std::tanh(f / 20.0) + 0.03 * std::sin(4.0 * q) + 0.005 * g(rng);
  }
  return d;
}

TrainingOptions fixed_work_options(std::size_t m, int evaluations) {
  TrainingOptions o;
  o.num_inducing = m;
  o.optimiser.max_evaluations = evaluations;
  o.optimiser.max_iterations = 1000000;
  o.warm_start_iterations = 3;  // both training stages share the budget (same cost each)
  o.optimiser.gradient_tolerance = 0.0;
  o.optimiser.relative_tolerance = 0.0;
  return o;
}

void BM_SpgpTraining(benchmark::State& state) {
  const auto n = static_cast<Eigen::Index>(state.range(0));
  const Data data = make_data(n, 1);
  const TrainingOptions opt = fixed_work_options(kTrainInducing, kTrainEvaluations);
  int evaluations = 0;
  for (auto _ : state) {
    const exo::spgp::TrainingResult r = exo::spgp::train(data.x, data.y, opt);
    evaluations = r.report.evaluations;
    benchmark::DoNotOptimize(r.model.alpha.data());
  }
  state.counters["N"] = static_cast<double>(n);
  state.counters["evaluations"] = evaluations;
}

// Models for the prediction benchmarks, trained once (a short run: timing does not depend on
// how well the hyperparameters converged).
const Model& trained_model(long m) {
  static std::map<long, Model> cache;
  auto it = cache.find(m);
  if (it == cache.end()) {
    const Data data = make_data(2000, 2);
    it = cache
             .emplace(m, exo::spgp::train(data.x, data.y,
                                          fixed_work_options(static_cast<std::size_t>(m), 30))
                             .model)
             .first;
  }
  return it->second;
}

std::vector<std::array<double, 2>> query_points() {
  const Data q = make_data(1024, 3);
  std::vector<std::array<double, 2>> pts(1024);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    pts[i] = {q.x(static_cast<Eigen::Index>(i), 0), q.x(static_cast<Eigen::Index>(i), 1)};
  }
  return pts;
}

void BM_SpgpPredict(benchmark::State& state) {
  auto pred = std::make_unique<Predictor>();
  if (!pred->load(trained_model(state.range(0))).ok()) {
    state.SkipWithError("model did not load");
    return;
  }
  const auto pts = query_points();
  std::size_t i = 0;
  for (auto _ : state) {
    const exo::spgp::Prediction p = pred->predict(pts[i]);
    benchmark::DoNotOptimize(p);
    i = (i + 1) & 1023u;
  }
  state.counters["M"] = static_cast<double>(state.range(0));
}

void BM_SpgpPredictFourJoints(benchmark::State& state) {
  std::array<std::unique_ptr<Predictor>, 4> preds;
  for (auto& p : preds) {
    p = std::make_unique<Predictor>();
    if (!p->load(trained_model(state.range(0))).ok()) {
      state.SkipWithError("model did not load");
      return;
    }
  }
  const auto pts = query_points();
  std::size_t i = 0;
  for (auto _ : state) {
    for (std::size_t j = 0; j < 4; ++j) {
      const exo::spgp::Prediction p = preds[j]->predict(pts[(i + j) & 1023u]);
      benchmark::DoNotOptimize(p);
    }
    i = (i + 4) & 1023u;
  }
  state.counters["M"] = static_cast<double>(state.range(0));
}

BENCHMARK(BM_SpgpTraining)
    ->Arg(kTrainSizes[0])
    ->Arg(kTrainSizes[1])
    ->Arg(kTrainSizes[2])
    ->Arg(kTrainSizes[3])
    ->Arg(kTrainSizes[4])
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->Repetitions(3)
    ->UseRealTime();
BENCHMARK(BM_SpgpPredict)
    ->Arg(kPredictInducing[0])
    ->Arg(kPredictInducing[1])
    ->Arg(kPredictInducing[2])
    ->Unit(benchmark::kNanosecond);
BENCHMARK(BM_SpgpPredictFourJoints)->Arg(50)->Unit(benchmark::kNanosecond);

// Keeps the best (lowest) real and CPU time of each benchmark, in seconds, for the summary.
// Both are printed: on a shared machine real time includes preemption by other processes.
class SummaryReporter : public benchmark::ConsoleReporter {
 public:
  // No colour codes: the output is meant for logs and docs.
  SummaryReporter() : ConsoleReporter(OO_Tabular) {}

  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      if (r.run_type != Run::RT_Iteration || r.error_occurred) continue;
      const double unit = benchmark::GetTimeUnitMultiplier(r.time_unit);
      keep(real_, r.run_name.str(), r.GetAdjustedRealTime() / unit);
      keep(cpu_, r.run_name.str(), r.GetAdjustedCPUTime() / unit);
    }
    ConsoleReporter::ReportRuns(runs);
  }
  double real(const std::string& name) const { return find(real_, name); }
  double cpu(const std::string& name) const { return find(cpu_, name); }

 private:
  static void keep(std::map<std::string, double>& m, const std::string& name, double v) {
    auto [it, inserted] = m.emplace(name, v);
    if (!inserted) it->second = std::min(it->second, v);
  }
  static double find(const std::map<std::string, double>& m, const std::string& name) {
    const auto it = m.find(name);
    return it == m.end() ? std::nan("") : it->second;
  }
  std::map<std::string, double> real_, cpu_;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  SummaryReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);

  // Least-squares slope of log t against log N, for real and for CPU time.
  const auto slope_of = [](const std::vector<double>& lx, const std::vector<double>& ly) {
    const double n = static_cast<double>(lx.size());
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (std::size_t i = 0; i < lx.size(); ++i) {
      sx += lx[i];
      sy += ly[i];
      sxx += lx[i] * lx[i];
      sxy += lx[i] * ly[i];
    }
    return (n * sxy - sx * sy) / (n * sxx - sx * sx);
  };
  std::vector<double> log_n, log_real, log_cpu;
  std::string line;
  for (long n : kTrainSizes) {
    const std::string name =
        "BM_SpgpTraining/" + std::to_string(n) + "/iterations:1/repeats:3/real_time";
    const double t = reporter.real(name);
    const double c = reporter.cpu(name);
    if (!std::isfinite(t) || !std::isfinite(c)) continue;
    log_n.push_back(std::log(static_cast<double>(n)));
    log_real.push_back(std::log(t));
    log_cpu.push_back(std::log(c));
    char buf[80];
    std::snprintf(buf, sizeof buf, " N=%ld: %.3f s (CPU %.3f s);", n, t, c);
    line += buf;
  }
  if (log_n.size() >= 2) {
    std::printf("summary: spgp training, M=%zu, %d likelihood+gradient evaluations:%s\n",
                kTrainInducing, kTrainEvaluations, line.c_str());
    std::printf(
        "summary: spgp training growth exponent in N = %.2f real time, %.2f CPU time "
        "(log-log least squares; FITC is O(N M^2): expect ~1)\n",
        slope_of(log_n, log_real), slope_of(log_n, log_cpu));
  }
  for (long m : kPredictInducing) {
    const std::string name = "BM_SpgpPredict/" + std::to_string(m);
    const double t = reporter.real(name);
    if (std::isfinite(t)) {
      std::printf(
          "summary: spgp predict (mean+variance), M=%ld: %.3f us per sample "
          "(CPU %.3f us)\n",
          m, t * 1e6, reporter.cpu(name) * 1e6);
    }
  }
  const double four = reporter.real("BM_SpgpPredictFourJoints/50");
  if (std::isfinite(four)) {
    std::printf(
        "summary: spgp predict four joints, M=50: %.3f us per cycle (CPU %.3f us; "
        "target < 20 us: %s)\n",
        four * 1e6, reporter.cpu("BM_SpgpPredictFourJoints/50") * 1e6,
        four * 1e6 < 20.0 ? "met" : "NOT met");
  }
  benchmark::Shutdown();
  return 0;
}
