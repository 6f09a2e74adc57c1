#pragma once
/// exo_learner's checkpoint: the planner's state (both legs' learning states as
/// learning::serialize_checkpoint writes them: distributions, update counts, best policy, batch
/// in progress, RNG), the policy and rollout id counters, the record counters, the SPGP data
/// window and the last IntentModel id. Written atomically (learning::write_file_atomic: write,
/// fsync, rename, fsync the directory) after every update and at shutdown.
///
/// Format (text, version 1):
///   exo-learner-checkpoint 1
///   next_policy_id <n> / next_rollout_id <n> / model_id <n>
///   counters <10 numbers>
///   leg <0|1> <bytes>  + that many bytes of a learning checkpoint   (or: leg <l> none)
///   window <joint> <pairs> <dim>  + one line per pair: x_1 .. x_dim y (C99 hex floats)
///   checksum <FNV-1a 64 of everything before>
/// Not real-time safe.

#include <cstdint>
#include <optional>
#include <string>

#include "intent_data.hpp"
#include "learning/checkpoint.hpp"
#include "learning/expected.hpp"
#include "rollout_planner.hpp"

namespace exo::learner {

inline constexpr std::uint32_t kLearnerCheckpointVersion = 1;

struct LearnerCheckpoint {
  PlannerState planner;
  IntentWindow window;
  std::size_t window_dim = 2;  ///< features per pair
  std::uint32_t model_id = 0;  ///< last IntentModel published (0: none)
};

std::string serialize_learner_checkpoint(const LearnerCheckpoint& c);
learning::Expected<LearnerCheckpoint, learning::CheckpointError> parse_learner_checkpoint(
    const std::string& text, const std::string& name);

[[nodiscard]] std::optional<learning::CheckpointError> save_learner_checkpoint(
    const std::string& path, const LearnerCheckpoint& c);
/// kIo with ENOENT's text when the file does not exist (the caller checks existence first).
learning::Expected<LearnerCheckpoint, learning::CheckpointError> load_learner_checkpoint(
    const std::string& path);

}  // namespace exo::learner
