#pragma once
/// CycleRecord sample -> the planner's input (online in exo_learner's worker, offline in
/// --train-from). Not real-time (allocates the points).

#include "exo_types/cycle_record.h"
#include "rollout_planner.hpp"

namespace exo::learner {

RecordInput to_record_input(const exo::CycleRecord& sample);

}  // namespace exo::learner
