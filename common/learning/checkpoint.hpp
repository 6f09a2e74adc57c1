#pragma once
/// Checkpoints of the whole learning state (PolicyLearner's LearningState): distributions,
/// adaptation state (success rate, evolution paths, covariance), update counts, the batch in
/// progress, reused rollouts, best policy, RNG state and counters.
///
/// Format: text, one field per line, doubles as C99 hex floats so every bit survives; first
/// line `exo-learning-checkpoint <version>`, last line `checksum <FNV-1a 64 of all bytes
/// before it>`. A file that is truncated, altered or of another version is refused with a
/// message saying which.
/// Writing is atomic: a temporary file beside the target is written, fsync'ed and renamed over
/// it, then the directory is fsync'ed, so a crash leaves the old or the new checkpoint, never
/// half of one. Not real-time safe (file I/O).

#include <cstdint>
#include <optional>
#include <string>

#include "learning/expected.hpp"
#include "learning/policy_learner.hpp"

namespace exo::learning {

/// Version this build writes and the only one it reads.
inline constexpr std::uint32_t kCheckpointVersion = 2;  // 2: adaptation scale (PI^BB)

/// Why a checkpoint could not be written or read.
struct CheckpointError {
  enum class Kind {
    kIo,             ///< the file system refused (message has errno's text)
    kNotCheckpoint,  ///< no checkpoint header
    kChecksum,       ///< truncated or altered
    kVersion,        ///< written by another format version
    kFormat,         ///< checksum fine but the content does not parse (a bug or a hand edit)
  };
  Kind kind = Kind::kIo;
  std::string message;  ///< one line, names the file
};

/// The text of a checkpoint (header, fields, checksum line).
std::string serialize_checkpoint(const LearningState& state);
/// Parses checkpoint text; `name` stands for the file in messages.
Expected<LearningState, CheckpointError> parse_checkpoint(const std::string& text,
                                                          const std::string& name);

/// Writes `text` to `path` atomically: `path.tmp` is written, fsync'ed and renamed over `path`,
/// then the directory is fsync'ed. nullopt on success; the error (kIo) names the file.
[[nodiscard]] std::optional<CheckpointError> write_file_atomic(const std::string& path,
                                                               const std::string& text);

/// Writes `state` to `path` atomically. nullopt on success.
[[nodiscard]] std::optional<CheckpointError> save_checkpoint(const std::string& path,
                                                             const LearningState& state);
/// Reads a checkpoint written by save_checkpoint.
Expected<LearningState, CheckpointError> load_checkpoint(const std::string& path);

/// FNV-1a, 64 bit, of `text` (the checkpoint's checksum).
std::uint64_t fnv1a64(const std::string& text);

}  // namespace exo::learning
