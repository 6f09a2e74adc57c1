#pragma once
// A learner-side gait cycle as the CycleRecord sample's points (the inverse of
// learner::to_record_input), for the tools and tests that play the trajectory service.

#include "exo_types/cycle_record.h"
#include "learning/cost.hpp"

namespace exo::learner::testing {

inline void fill_points(const learning::GaitCycle& cycle, exo::CycleRecord& record) {
  record.points().resize(cycle.points.size());
  for (std::size_t i = 0; i < cycle.points.size(); ++i) {
    const learning::GaitPoint& g = cycle.points[i];
    exo::CyclePoint& pt = record.points()[i];
    pt.phase_rad(g.phase_rad);
    for (std::size_t j = 0; j < kJoints; ++j) {
      const auto jj = static_cast<Eigen::Index>(j);
      pt.q_rad()[j] = g.q_rad[jj];
      pt.q_d_rad()[j] = g.q_d_rad[jj];
      pt.q_intent_rad()[j] = g.q_intent_rad[jj];
      pt.cuff_force_n()[j] = g.force_n[jj];
      pt.kp_nm_per_rad()[j] = g.kp_nm_per_rad[jj];
      pt.qdd_d_rad_s2()[j] = g.qdd_d_rad_s2[jj];
    }
  }
}

}  // namespace exo::learner::testing
