#include "sim/sim_config.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

namespace exo::sim {

HipKnee HipKnee::from_config(const config::Node& node, HipKnee base, double lo, double hi) {
  HipKnee v;
  v.hip = node.get_or_in("hip", base.hip, lo, hi);
  v.knee = node.get_or_in("knee", base.knee, lo, hi);
  return v;
}

namespace {

CuffParams cuff_from(const config::Node& n, const CuffParams& base) {
  CuffParams c;
  c.position_m = n.get_or_in("position_m", base.position_m, 0.01, 1.0);
  c.stiffness_n_m = n.get_or_in("stiffness_n_m", base.stiffness_n_m, 1.0, 1e6);
  c.damping_ns_m = n.get_or_in("damping_ns_m", base.damping_ns_m, 0.0, 1e4);
  return c;
}

std::string resolve_relative_to(const std::string& config_file, const std::string& path) {
  const std::filesystem::path p(path);
  if (p.is_absolute()) return path;
  const std::filesystem::path base = std::filesystem::path(config_file).parent_path();
  return (base / p).lexically_normal().string();
}

}  // namespace

std::vector<CadenceChange> CadenceChange::list_from_config(const config::Node& parent,
                                                           const std::string& key) {
  std::vector<CadenceChange> out;
  if (!parent.has(key)) return out;
  for (const config::Node& n : parent.children(key, 0, 64)) {
    CadenceChange c;
    c.at_s = n.get_in("at_s", 0.0, 1e6);
    c.factor = n.get_in("factor", 0.25, 4.0);
    out.push_back(c);
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const CadenceChange& a, const CadenceChange& b) { return a.at_s < b.at_s; });
  return out;
}

SimConfig SimConfig::from_config(const config::Node& node) {
  SimConfig c;
  if (auto ph = node.child_if("physics")) {
    c.rate_hz = ph->get_or_in("rate_hz", c.rate_hz, 5000.0, 100000.0);
    c.integrator = ph->get_enum_or(
        "integrator", c.integrator,
        {{"rk4", Integrator::kRk4}, {"semi_implicit_euler", Integrator::kSemiImplicitEuler}});
  }
  c.seed = node.get_or<std::uint64_t>("seed", c.seed);

  bool exo_thigh_length_given = false;
  if (auto exo = node.child_if("exo")) {
    if (auto leg = exo->child_if("leg")) {
      c.exo = control::LegParams::from_config(*leg);
      if (auto th = leg->child_if("thigh")) exo_thigh_length_given = th->has("length_m");
    }
    if (auto d = exo->child_if("drive")) {
      if (auto t = d->child_if("torque_limit_nm")) {
        c.drive.torque_limit_nm = HipKnee::from_config(*t, c.drive.torque_limit_nm, 0.0, 1000.0);
      }
      c.drive.time_constant_s = d->get_or_in("time_constant_s", c.drive.time_constant_s, 0.0, 0.1);
    }
  }
  if (auto pilot = node.child_if("pilot")) {
    if (auto leg = pilot->child_if("leg")) c.pilot = control::LegParams::from_config(*leg);
    if (auto m = pilot->child_if("muscle")) {
      if (auto k = m->child_if("stiffness_nm_rad")) {
        c.muscle.stiffness_nm_rad = HipKnee::from_config(*k, c.muscle.stiffness_nm_rad, 0.0, 5000);
      }
      if (auto d = m->child_if("damping_nms_rad")) {
        c.muscle.damping_nms_rad = HipKnee::from_config(*d, c.muscle.damping_nms_rad, 0.0, 500);
      }
      if (auto t = m->child_if("torque_limit_nm")) {
        c.muscle.torque_limit_nm = HipKnee::from_config(*t, c.muscle.torque_limit_nm, 0.0, 1000);
      }
      c.muscle.gravity_compensation =
          m->get_or("gravity_compensation", c.muscle.gravity_compensation);
      c.muscle.feedforward = m->get_or("feedforward", c.muscle.feedforward);
    }
  }
  // The exoskeleton's thigh link is adjusted to the pilot, so that the knee axes coincide.
  if (!exo_thigh_length_given) {
    c.exo.thigh.length_m = c.pilot.thigh.length_m;
  } else if (std::abs(c.exo.thigh.length_m - c.pilot.thigh.length_m) > 1e-3) {
    node.fail("exo.leg.thigh.length_m",
              "must equal the pilot's thigh length " + std::to_string(c.pilot.thigh.length_m) +
                  " m within 1 mm (the knee axes of exoskeleton and pilot coincide)");
  }
  if (c.exo.thigh.com_m > c.exo.thigh.length_m) {
    node.fail("exo.leg.thigh.com_m", "centre of mass lies beyond the thigh length " +
                                         std::to_string(c.exo.thigh.length_m) +
                                         " m (adjusted to the pilot's thigh)");
  }

  if (auto cuffs = node.child_if("cuffs")) {
    if (auto t = cuffs->child_if("thigh")) c.thigh_cuff = cuff_from(*t, c.thigh_cuff);
    if (auto s = cuffs->child_if("shank")) c.shank_cuff = cuff_from(*s, c.shank_cuff);
    c.cuffs_attached = cuffs->get_or("attached", c.cuffs_attached);
  }
  if (c.thigh_cuff.position_m > c.pilot.thigh.length_m) {
    node.fail("cuffs.thigh.position_m", "cuff lies beyond the thigh");
  }
  if (c.shank_cuff.position_m > std::min(c.pilot.shank.length_m, c.exo.shank.length_m)) {
    node.fail("cuffs.shank.position_m", "cuff lies beyond the shank");
  }

  if (auto lim = node.child_if("joint_limits")) {
    if (auto mn = lim->child_if("min_deg")) {
      c.limits.min_deg = HipKnee::from_config(*mn, c.limits.min_deg, -90.0, 90.0);
    }
    if (auto mx = lim->child_if("max_deg")) {
      c.limits.max_deg = HipKnee::from_config(*mx, c.limits.max_deg, 0.0, 180.0);
    }
    c.limits.stiffness_nm_rad =
        lim->get_or_in("stiffness_nm_rad", c.limits.stiffness_nm_rad, 0.0, 1e5);
    c.limits.damping_nms_rad =
        lim->get_or_in("damping_nms_rad", c.limits.damping_nms_rad, 0.0, 1e3);
    if (c.limits.min_deg.hip >= c.limits.max_deg.hip) lim->fail("max_deg", "hip range is empty");
    if (c.limits.min_deg.knee >= c.limits.max_deg.knee) lim->fail("max_deg", "knee range is empty");
  }

  if (auto s = node.child_if("sensors")) {
    SensorParams& p = c.sensors;
    p.encoder_counts_per_rad =
        s->get_or_in("encoder_counts_per_rad", p.encoder_counts_per_rad, 1.0, 1e9);
    if (auto f = s->child_if("cuff_force")) {
      p.cuff_noise_std_n = f->get_or_in("noise_std_n", p.cuff_noise_std_n, 0.0, 100.0);
      if (f->has("offset_n")) {
        const std::vector<double> off = f->get_list<double>("offset_n", kJoints, kJoints);
        for (std::size_t j = 0; j < kJoints; ++j) p.cuff_offset_n[j] = off[j];
      }
    }
    if (auto t = s->child_if("torque")) {
      p.torque_noise_std_nm = t->get_or_in("noise_std_nm", p.torque_noise_std_nm, 0.0, 100.0);
    }
    if (auto i = s->child_if("inclinometer")) {
      p.inclinometer_noise_std_rad =
          i->get_or_in("noise_std_rad", p.inclinometer_noise_std_rad, 0.0, 1.0);
      p.inclinometer_segment = i->get_enum_or(
          "segment", p.inclinometer_segment,
          {{"thigh", InclinometerSegment::kThigh}, {"shank", InclinometerSegment::kShank}});
    }
    if (auto sw = s->child_if("foot_switch")) {
      p.switch_chatter_s = sw->get_or_in("chatter_s", p.switch_chatter_s, 0.0, 0.1);
      p.switch_toggle_probability =
          sw->get_or_in("toggle_probability", p.switch_toggle_probability, 0.0, 1.0);
    }
  }

  const config::Node gait = node.child("gait");
  c.profile_path = resolve_relative_to(node.file(), gait.get<std::string>("profile"));
  c.profile = GaitProfile::load(c.profile_path);
  c.harmonics = gait.get_or_in("harmonics", c.harmonics, 1, FourierCurve::kMaxHarmonics);
  c.cadence_changes = CadenceChange::list_from_config(gait, "cadence_changes");
  if (2 * static_cast<std::size_t>(c.harmonics) >= c.profile.knee_deg.size()) {
    gait.fail("harmonics", std::to_string(c.harmonics) + " harmonics need more than " +
                               std::to_string(2 * c.harmonics) + " samples; the profile has " +
                               std::to_string(c.profile.knee_deg.size()));
  }
  c.validate();
  return c;
}

void SimConfig::validate() const {
  const auto bad = [](const std::string& what) {
    throw std::invalid_argument("SimConfig: " + what);
  };
  if (!(rate_hz >= 5000.0) || !std::isfinite(rate_hz)) bad("rate_hz must be >= 5000");
  if (profile.knee_deg.empty()) bad("profile has no samples (load one with GaitProfile::load)");
  if (2 * static_cast<std::size_t>(harmonics) >= profile.knee_deg.size() || harmonics < 1 ||
      harmonics > FourierCurve::kMaxHarmonics) {
    bad("harmonics do not fit the profile's sample count");
  }
  if (std::abs(exo.thigh.length_m - pilot.thigh.length_m) > 1e-3) {
    bad("exo.thigh.length_m must equal pilot.thigh.length_m within 1 mm");
  }
  if (thigh_cuff.position_m > pilot.thigh.length_m) bad("thigh cuff lies beyond the thigh");
  if (shank_cuff.position_m > std::min(pilot.shank.length_m, exo.shank.length_m)) {
    bad("shank cuff lies beyond the shank");
  }
  if (drive.time_constant_s < 0.0) bad("drive.time_constant_s must be >= 0");
  for (std::size_t i = 0; i < cadence_changes.size(); ++i) {
    const CadenceChange& c = cadence_changes[i];
    const std::string at = "cadence_changes[" + std::to_string(i) + "]";
    if (!(c.at_s >= 0.0) || !std::isfinite(c.at_s)) bad(at + ".at_s must be finite and >= 0");
    if (!(c.factor >= 0.25 && c.factor <= 4.0)) bad(at + ".factor must lie in [0.25, 4]");
    if (i > 0 && c.at_s < cadence_changes[i - 1].at_s) bad(at + " is not sorted by at_s");
  }
}

}  // namespace exo::sim
