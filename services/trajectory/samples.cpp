#include "samples.hpp"

namespace exo::trajectory {

namespace {

template <typename Array>
void to_joint_vector(const Array& a, JointVector& v) noexcept {
  for (std::size_t j = 0; j < kJoints; ++j) v[static_cast<int>(j)] = a[j];
}

template <typename Array>
void from_joint_vector(const JointVector& v, Array& a) noexcept {
  for (std::size_t j = 0; j < kJoints; ++j) a[j] = v[static_cast<int>(j)];
}

bool copy_basis(const std::vector<double>& in, motion::BasisVector& out) noexcept {
  if (in.size() > static_cast<std::size_t>(motion::kMaxBasis)) return false;
  out.resize(static_cast<Eigen::Index>(in.size()));
  for (std::size_t k = 0; k < in.size(); ++k) out[static_cast<Eigen::Index>(k)] = in[k];
  return true;
}

void copy_basis(const motion::BasisVector& in, std::vector<double>& out) {
  out.assign(in.data(), in.data() + in.size());
}

}  // namespace

void to_gait_sample(const exo::GaitPhase& in, motion::GaitSample& out) noexcept {
  out.seq = in.seq();
  out.source_stamp_ns = in.source_stamp_ns();
  to_joint_vector(in.phase_rad(), out.phase_rad);
  out.omega_rad_s = in.omega_rad_s();
  to_joint_vector(in.amplitude(), out.amplitude);
  out.heel_strike_mask = in.heel_strike_mask();
  switch (in.state()) {
    case exo::GAIT_WALKING:
      out.state = motion::GaitState::kWalking;
      break;
    case exo::GAIT_LOST:
      out.state = motion::GaitState::kLost;
      break;
    case exo::GAIT_STANDING:
    default:
      out.state = motion::GaitState::kStanding;
      break;
  }
}

void to_desired_trajectory(const motion::DesiredSample& in, exo::DesiredTrajectory& out) noexcept {
  out.seq(in.seq);
  out.source_stamp_ns(in.source_stamp_ns);
  from_joint_vector(in.q_d_rad, out.q_d_rad());
  from_joint_vector(in.qd_d_rad_s, out.qd_d_rad_s());
  from_joint_vector(in.qdd_d_rad_s2, out.qdd_d_rad_s2());
  from_joint_vector(in.kp_nm_per_rad, out.kp_nm_per_rad());
  from_joint_vector(in.kd_nm_s_per_rad, out.kd_nm_s_per_rad());
  for (std::size_t l = 0; l < kLegs; ++l) {
    out.policy_id()[l] = in.policy_id[l];
    out.rollout_id()[l] = in.rollout_id[l];
  }
}

bool from_policy_sample(const exo::Policy& in, motion::Policy& out, std::string* why) {
  out.policy_id = in.policy_id();
  out.rollout_id = in.rollout_id();
  out.update_count = in.update_count();
  out.exploring = in.exploring();
  for (std::size_t j = 0; j < kJoints; ++j) {
    const exo::JointPolicy& src = in.joints()[j];
    motion::JointPolicy& dst = out.joints[j];
    dst.goal_rad = src.goal_rad();
    dst.goal_noise_rad = src.goal_noise_rad();
    const bool sizes_ok = copy_basis(src.shape_weights(), dst.shape_weights) &&
                          copy_basis(src.gain_weights(), dst.gain_weights) &&
                          copy_basis(src.shape_noise(), dst.shape_noise) &&
                          copy_basis(src.gain_noise(), dst.gain_noise);
    if (!sizes_ok) {
      if (why != nullptr) {
        *why = std::string(kJointNames[j]) + ": a weight vector has more than " +
               std::to_string(motion::kMaxBasis) + " entries";
      }
      return false;
    }
  }
  return true;
}

void to_policy_sample(const motion::Policy& in, exo::Policy& out) {
  out.policy_id(in.policy_id);
  out.rollout_id(in.rollout_id);
  out.update_count(in.update_count);
  out.exploring(in.exploring);
  for (std::size_t j = 0; j < kJoints; ++j) {
    const motion::JointPolicy& src = in.joints[j];
    exo::JointPolicy& dst = out.joints()[j];
    dst.goal_rad(src.goal_rad);
    dst.goal_noise_rad(src.goal_noise_rad);
    copy_basis(src.shape_weights, dst.shape_weights());
    copy_basis(src.gain_weights, dst.gain_weights());
    copy_basis(src.shape_noise, dst.shape_noise());
    copy_basis(src.gain_noise, dst.gain_noise());
  }
}

void to_cycle_record(const motion::CycleData& in, exo::CycleRecord& out) {
  out.policy_id(in.policy_id);
  out.rollout_id(in.rollout_id);
  out.cycle_index(in.cycle_index);
  out.leg(in.leg);
  out.start_stamp_ns(in.start_stamp_ns);
  out.duration_ns(in.duration_ns);
  out.first_seq(in.first_seq);
  out.last_seq(in.last_seq);
  out.missing_samples(in.missing_samples);
  const auto count = static_cast<std::size_t>(std::max(in.point_count, 0));
  out.points().resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    const motion::CyclePoint& p = in.points[i];
    exo::CyclePoint& q = out.points()[i];
    q.phase_rad(p.phase_rad);
    from_joint_vector(p.q_rad, q.q_rad());
    from_joint_vector(p.q_d_rad, q.q_d_rad());
    from_joint_vector(p.q_intent_rad, q.q_intent_rad());
    from_joint_vector(p.cuff_force_n, q.cuff_force_n());
    from_joint_vector(p.kp_nm_per_rad, q.kp_nm_per_rad());
    from_joint_vector(p.qdd_d_rad_s2, q.qdd_d_rad_s2());
  }
}

}  // namespace exo::trajectory
