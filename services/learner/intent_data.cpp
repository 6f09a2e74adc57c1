#include "intent_data.hpp"

#include <chrono>
#include <cmath>
#include <exception>
#include <memory>
#include <span>
#include <utility>

#include "learning/spgp/predictor.hpp"
#include "learning/spgp/train.hpp"

namespace exo::learner {

void IntentData::add_cycle(const learning::GaitCycle& cycle) {
  if (cycle.leg >= kLegs || cycle.points.size() < 2) return;
  const std::size_t first = 2 * static_cast<std::size_t>(cycle.leg);
  for (std::size_t i = 1; i < cycle.points.size(); ++i) {
    const learning::GaitPoint& prev = cycle.points[i - 1];
    const learning::GaitPoint& cur = cycle.points[i];
    spgp::FeatureFrame f;
    f.q_prev_rad = prev.q_rad;
    f.cuff_force_n = prev.force_n;
    for (std::size_t j = first; j < first + 2; ++j) {
      IntentPair p;
      spgp::make_input(config_.features, j, f,
                       std::span<double>(p.x.data(), config_.features.size));
      p.y = cur.q_rad[static_cast<Eigen::Index>(j)];
      bool finite = std::isfinite(p.y);
      for (std::size_t d = 0; d < config_.features.size; ++d)
        finite = finite && std::isfinite(p.x[d]);
      if (!finite) continue;
      window_[j].push_back(p);
      while (window_[j].size() > config_.window_points) window_[j].pop_front();
    }
  }
  new_cycles_ += 1;
}

std::size_t IntentData::smallest() const {
  std::size_t n = window_[0].size();
  for (const auto& w : window_) n = std::min(n, w.size());
  return n;
}

bool IntentData::ready() const {
  return config_.enabled && smallest() >= config_.min_points &&
         new_cycles_ >= config_.train_every_cycles;
}

TrainingSet IntentData::snapshot() {
  TrainingSet s;
  const auto d = static_cast<Eigen::Index>(config_.features.size);
  for (std::size_t j = 0; j < kJoints; ++j) {
    const auto n = static_cast<Eigen::Index>(window_[j].size());
    s.inputs[j].resize(n, d);
    s.targets[j].resize(n);
    Eigen::Index r = 0;
    for (const IntentPair& p : window_[j]) {
      for (Eigen::Index c = 0; c < d; ++c) s.inputs[j](r, c) = p.x[static_cast<std::size_t>(c)];
      s.targets[j][r] = p.y;
      ++r;
    }
  }
  new_cycles_ = 0;
  return s;
}

void IntentData::restore(IntentWindow window) {
  for (auto& w : window) {
    while (w.size() > config_.window_points) w.pop_front();
  }
  window_ = std::move(window);
  // A restored window is trained on at the first chance (once it holds min_points): a resumed
  // learner, or one trained offline (--train-from), publishes its model at the start instead of
  // after train_every_cycles more cycles.
  new_cycles_ = config_.train_every_cycles;
}

TrainedIntent train_intent(const TrainingSet& set, const spgp::TrainingOptions& options) {
  TrainedIntent out;
  const auto t0 = std::chrono::steady_clock::now();
  out.points = static_cast<std::size_t>(set.targets[0].size());
  try {
    for (std::size_t j = 0; j < kJoints; ++j) {
      out.points = std::min(out.points, static_cast<std::size_t>(set.targets[j].size()));
      spgp::TrainingResult r = spgp::train(set.inputs[j], set.targets[j], options);
      if (const spgp::Status s = r.model.validate(); !s.ok()) {
        out.error = std::string(kJointNames[j]) + ": " + s.reason;
        return out;
      }
      // About 160 kB of fixed-capacity storage: on the heap, not on this thread's stack.
      auto holder = std::make_unique<spgp::Predictor>();
      spgp::Predictor& predictor = *holder;
      if (const spgp::Status s = predictor.load(r.model); !s.ok()) {
        out.error = std::string(kJointNames[j]) + ": " + s.reason;
        return out;
      }
      double sq = 0.0;
      for (Eigen::Index i = 0; i < set.inputs[j].rows(); ++i) {
        std::array<double, spgp::kMaxInputs> x{};
        for (Eigen::Index c = 0; c < set.inputs[j].cols(); ++c) {
          x[static_cast<std::size_t>(c)] = set.inputs[j](i, c);
        }
        const double mean = predictor.predict_mean(
            std::span<const double>(x.data(), static_cast<std::size_t>(set.inputs[j].cols())));
        sq += (mean - set.targets[j][i]) * (mean - set.targets[j][i]);
      }
      out.rmse_rad[j] =
          std::sqrt(sq / std::max<double>(1.0, static_cast<double>(set.inputs[j].rows())));
      out.models[j] = std::move(r.model);
    }
  } catch (const std::exception& e) {
    out.error = e.what();
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

IntentTrainer::IntentTrainer(spgp::TrainingOptions options) : options_(std::move(options)) {
  options_.optimiser.cancel = &cancel_;
  thread_ = std::thread([this] { run(); });
}

IntentTrainer::~IntentTrainer() {
  cancel_.store(true);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

bool IntentTrainer::submit(TrainingSet set) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (running_ || job_ || result_) return false;
    job_ = std::move(set);
    running_ = true;
  }
  cv_.notify_all();
  return true;
}

std::optional<TrainedIntent> IntentTrainer::poll() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::optional<TrainedIntent> r = std::move(result_);
  result_.reset();
  return r;
}

bool IntentTrainer::busy() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return running_;
}

void IntentTrainer::run() {
  while (true) {
    TrainingSet set;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [this] { return stop_ || job_.has_value(); });
      if (stop_) return;
      set = std::move(*job_);
      job_.reset();
    }
    TrainedIntent r = train_intent(set, options_);
    std::lock_guard<std::mutex> lock(mutex_);
    result_ = std::move(r);
    running_ = false;
  }
}

}  // namespace exo::learner
