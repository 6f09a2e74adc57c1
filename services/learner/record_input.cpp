#include "record_input.hpp"

namespace exo::learner {

RecordInput to_record_input(const exo::CycleRecord& s) {
  RecordInput in;
  in.policy_id = s.policy_id();
  in.rollout_id = s.rollout_id();
  in.leg = s.leg();
  in.cycle.leg = s.leg();
  in.cycle.points.resize(s.points().size());
  for (std::size_t i = 0; i < s.points().size(); ++i) {
    const exo::CyclePoint& p = s.points()[i];
    learning::GaitPoint& g = in.cycle.points[i];
    g.phase_rad = p.phase_rad();
    for (std::size_t j = 0; j < kJoints; ++j) {
      const auto jj = static_cast<Eigen::Index>(j);
      g.q_rad[jj] = p.q_rad()[j];
      g.q_d_rad[jj] = p.q_d_rad()[j];
      g.q_intent_rad[jj] = p.q_intent_rad()[j];
      g.force_n[jj] = p.cuff_force_n()[j];
      g.kp_nm_per_rad[jj] = p.kp_nm_per_rad()[j];
      g.qdd_d_rad_s2[jj] = p.qdd_d_rad_s2()[j];
    }
  }
  return in;
}

}  // namespace exo::learner
