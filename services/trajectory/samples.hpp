#pragma once
/// Conversions between the DDS samples of exo_trajectory and the plain structs of common/motion
/// (the library knows no DDS). The real-time ones (gait, desired) copy fixed-size arrays only;
/// the Policy and CycleRecord ones touch the samples' sequences and run on ordinary threads.

#include <cstdint>
#include <string>

#include "exo_types/cycle_record.h"
#include "exo_types/desired_trajectory.h"
#include "exo_types/gait_phase.h"
#include "exo_types/policy.h"
#include "motion/cycle_recorder.hpp"
#include "motion/generator.hpp"
#include "motion/policy.hpp"

namespace exo::trajectory {

/// GaitPhase -> the generator's input. Real-time safe.
void to_gait_sample(const exo::GaitPhase& in, motion::GaitSample& out) noexcept;

/// The generator's output -> DesiredTrajectory (per-leg policy and rollout ids). Real-time safe.
void to_desired_trajectory(const motion::DesiredSample& in, exo::DesiredTrajectory& out) noexcept;

/// Policy sample -> motion::Policy. Only the sizes the fixed-capacity vectors can hold are
/// checked here (false and `why` set when a sequence exceeds kMaxBasis); everything else is the
/// PolicyValidator's job. Allocation-free for `out` (fixed-capacity vectors); `why` is written
/// only on failure.
bool from_policy_sample(const exo::Policy& in, motion::Policy& out, std::string* why = nullptr);

/// motion::Policy -> Policy sample (for tests and tools). Allocates (sequences).
void to_policy_sample(const motion::Policy& in, exo::Policy& out);

/// A completed cycle -> CycleRecord. Allocates (the points sequence): publisher thread only.
void to_cycle_record(const motion::CycleData& in, exo::CycleRecord& out);

}  // namespace exo::trajectory
