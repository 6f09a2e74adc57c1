#pragma once
/// Training data and training of the SPGP intent model (Section 3.2) from CycleRecords, and the
/// thread that trains it. No DDS.
///
/// Data: from each record of leg L, for each joint j of leg L and each pair of consecutive
/// resampled points (i-1, i): x = features of point i-1 (q_{i-1}, F_{i-1}, ... as
/// exo_gait_phase's `features`), y = the measured angle q_i. Only the record's own leg's joints
/// are taken (both legs' records cover all four joints, over half-overlapping windows). The
/// newest `window_points` pairs per joint are kept. Note: the resampled points are about
/// 1/points of a cycle apart (12 ms at 100 points and 1.2 s), while exo_gait_phase predicts
/// from the frame 1 ms earlier; docs/learning.md discusses this.
/// Not real-time safe.

#include <array>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/joints.hpp"
#include "learner_config.hpp"
#include "learning/cost.hpp"
#include "learning/spgp/model.hpp"

namespace exo::learner {

/// One training pair: x (the first `features.size` entries used) and y.
struct IntentPair {
  std::array<double, spgp::kMaxInputs> x{};
  double y = 0.0;
};

/// Per-joint data windows (what a checkpoint stores).
using IntentWindow = std::array<std::deque<IntentPair>, kJoints>;

/// A copy of the windows for one training run.
struct TrainingSet {
  std::array<Eigen::MatrixXd, kJoints> inputs;
  std::array<Eigen::VectorXd, kJoints> targets;
};

/// Four trained joint models, or why training failed.
struct TrainedIntent {
  std::array<spgp::Model, kJoints> models;
  std::string error;                       ///< empty on success
  double seconds = 0.0;                    ///< wall time of the training
  std::size_t points = 0;                  ///< pairs per joint used (smallest joint)
  std::array<double, kJoints> rmse_rad{};  ///< training-set RMSE of each model
};

class IntentData {
 public:
  explicit IntentData(const IntentConfig& config) : config_(config) {}

  /// Adds the pairs of one leg cycle (cycle.leg selects the joints). Non-finite values skip
  /// their pair.
  void add_cycle(const learning::GaitCycle& cycle);
  /// Enough data, and enough new cycles since the last snapshot().
  bool ready() const;
  /// Copies the windows and restarts the count of new cycles.
  TrainingSet snapshot();

  const IntentWindow& window() const { return window_; }
  /// Takes a checkpointed window (cut to window_points); ready() as soon as it is big enough.
  void restore(IntentWindow window);
  std::size_t smallest() const;

 private:
  IntentConfig config_;
  IntentWindow window_;
  std::uint64_t new_cycles_ = 0;
};

/// Trains the four joint models (spgp::train); catches the library's exceptions into `error`.
TrainedIntent train_intent(const TrainingSet& set, const spgp::TrainingOptions& options);

/// Runs train_intent on its own thread, one job at a time.
class IntentTrainer {
 public:
  explicit IntentTrainer(spgp::TrainingOptions options);
  ~IntentTrainer();
  IntentTrainer(const IntentTrainer&) = delete;
  IntentTrainer& operator=(const IntentTrainer&) = delete;

  /// Starts a training job; false (and nothing happens) while one is running or not collected.
  bool submit(TrainingSet set);
  /// The finished job, once.
  std::optional<TrainedIntent> poll();
  bool busy() const;

 private:
  void run();

  spgp::TrainingOptions options_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::optional<TrainingSet> job_;
  std::optional<TrainedIntent> result_;
  bool running_ = false;
  bool stop_ = false;
  // Set by the destructor: a training in progress stops at its next L-BFGS iteration, so the
  // learner shuts down promptly on SIGTERM instead of waiting for the fit to finish.
  std::atomic<bool> cancel_{false};
  std::thread thread_;
};

}  // namespace exo::learner
