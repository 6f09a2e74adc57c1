#pragma once
// Scoring of a gait phase estimate against the simulator's ground truth; shared by the
// in-process test (tests/unit/gait/sim_tracking_test.cpp) and the process test
// (tests/integration/gait_phase_tracking_process_test.cpp).
//
// Phase convention. The simulator's true gait phase of a leg (GroundTruth::gait_phase_rad,
// columns gait_phase_right_rad / gait_phase_left_rad of the CSV) is 0 at that leg's own heel
// strike and grows to 2 pi over its cycle; the left leg is half a cycle behind the right one.
// The estimator (common/gait/phase_estimator.hpp) references the cycle to the left leg as the
// paper does (Eq. 14: left heel strike -> left leg 0, right leg pi; right heel strike -> right
// leg 0 (2 pi), left leg pi), so each of its hip phases is also 0 at the own leg's heel strike,
// and a knee leads its hip by knee_phase_bias_rad. Hence joint i of leg L is compared with
//   wrap(phi_i - true_phase_L - bias_i),  bias = (0, delta, 0, delta),
// (joints: 0 right hip, 1 right knee, 2 left hip, 3 left knee), with no extra pi anywhere.
//
// Steps. A step runs from one true heel strike (either leg) to the next. The simulator draws
// the gait period at each heel strike and the legs are half a cycle apart, so within a step
// the true gait frequency is constant: omega_true = pi / step duration.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace exo::gait::testing {

inline constexpr double kPi = 3.14159265358979323846;

inline double wrap_pm_pi(double x) {
  x = std::fmod(x + kPi, 2.0 * kPi);
  if (x < 0.0) x += 2.0 * kPi;
  return x - kPi;
}

/// Ground truth sampled at increasing times: the true phase of each leg (right, left).
struct TruthSeries {
  std::vector<double> t_s;
  std::vector<std::array<double, 2>> phase_rad;

  void add(double t, double right, double left) {
    t_s.push_back(t);
    phase_rad.push_back({right, left});
  }

  /// True phase of `leg` at time t, linearly interpolated between rows (across the wrap at
  /// heel strike). False outside the series.
  bool phase_at(double t, std::size_t leg, double& out) const {
    if (t_s.size() < 2 || t < t_s.front() || t > t_s.back()) return false;
    const auto it = std::upper_bound(t_s.begin(), t_s.end(), t);
    const std::size_t i =
        it == t_s.end() ? t_s.size() - 1 : static_cast<std::size_t>(it - t_s.begin());
    const std::size_t a = i - 1;
    const double p0 = phase_rad[a][leg];
    double p1 = phase_rad[i][leg];
    if (p1 < p0 - kPi) p1 += 2.0 * kPi;  // wrapped between the two rows
    const double dt = t_s[i] - t_s[a];
    const double w = dt > 0.0 ? (t - t_s[a]) / dt : 0.0;
    out = std::fmod(p0 + w * (p1 - p0), 2.0 * kPi);
    return true;
  }

  /// Times of the true heel strikes of both legs (a leg's phase wrapping from 2 pi to 0),
  /// interpolated between rows, sorted.
  std::vector<double> heel_strikes() const {
    std::vector<double> out;
    for (std::size_t leg = 0; leg < 2; ++leg) {
      for (std::size_t i = 1; i < t_s.size(); ++i) {
        const double p0 = phase_rad[i - 1][leg];
        const double p1 = phase_rad[i][leg];
        if (p1 < p0 - kPi) {
          const double before = 2.0 * kPi - p0;
          const double w = before / (before + p1);
          out.push_back(t_s[i - 1] + w * (t_s[i] - t_s[i - 1]));
        }
      }
    }
    std::sort(out.begin(), out.end());
    return out;
  }
};

/// One GaitPhase (or estimator output) at its frame's time.
struct Estimate {
  double t_s = 0.0;
  std::array<double, 4> phase_rad{};
  double omega_rad_s = 0.0;
  std::uint8_t state = 0;  // gait::GaitState
};

/// One estimate scored against the truth.
struct Scored {
  double t_s = 0.0;
  std::array<double, 4> error_rad{};  // wrapped into [-pi, pi)
  double omega_rad_s = 0.0;
  double omega_true_rad_s = 0.0;  // 0 when the sample lies outside the known steps
  std::uint8_t state = 0;
  double max_abs_error() const {
    double m = 0.0;
    for (double e : error_rad) m = std::max(m, std::abs(e));
    return m;
  }
};

/// Scores every estimate inside the truth series; `strikes` from TruthSeries::heel_strikes().
inline std::vector<Scored> score(const std::vector<Estimate>& est, const TruthSeries& truth,
                                 const std::vector<double>& strikes, double knee_bias_rad) {
  std::vector<Scored> out;
  out.reserve(est.size());
  for (const Estimate& e : est) {
    std::array<double, 2> truth_phase{};
    if (!truth.phase_at(e.t_s, 0, truth_phase[0]) || !truth.phase_at(e.t_s, 1, truth_phase[1])) {
      continue;
    }
    Scored s;
    s.t_s = e.t_s;
    s.omega_rad_s = e.omega_rad_s;
    s.state = e.state;
    for (std::size_t j = 0; j < 4; ++j) {
      const double bias = (j % 2 == 1) ? knee_bias_rad : 0.0;
      s.error_rad[j] = wrap_pm_pi(e.phase_rad[j] - truth_phase[j / 2] - bias);
    }
    const auto it = std::upper_bound(strikes.begin(), strikes.end(), e.t_s);
    if (it != strikes.begin() && it != strikes.end()) {
      s.omega_true_rad_s = kPi / (*it - *(it - 1));
    }
    out.push_back(s);
  }
  return out;
}

/// RMS phase error over the four joints of the samples with t in [t0, t1); NaN if none.
inline double rms_phase_error(const std::vector<Scored>& s, double t0, double t1) {
  double sum = 0.0;
  std::size_t n = 0;
  for (const Scored& x : s) {
    if (x.t_s < t0 || x.t_s >= t1) continue;
    for (double e : x.error_rad) sum += e * e;
    n += 4;
  }
  return n == 0 ? std::nan("") : std::sqrt(sum / static_cast<double>(n));
}

/// Largest |phase error| of any joint with t in [t0, t1).
inline double max_phase_error(const std::vector<Scored>& s, double t0, double t1) {
  double m = 0.0;
  for (const Scored& x : s) {
    if (x.t_s >= t0 && x.t_s < t1) m = std::max(m, x.max_abs_error());
  }
  return m;
}

/// RMS of the relative frequency error (omega / omega_true - 1) with t in [t0, t1); NaN if none.
inline double rms_frequency_error(const std::vector<Scored>& s, double t0, double t1) {
  double sum = 0.0;
  std::size_t n = 0;
  for (const Scored& x : s) {
    if (x.t_s < t0 || x.t_s >= t1 || x.omega_true_rad_s <= 0.0) continue;
    const double r = x.omega_rad_s / x.omega_true_rad_s - 1.0;
    sum += r * r;
    ++n;
  }
  return n == 0 ? std::nan("") : std::sqrt(sum / static_cast<double>(n));
}

/// Relative error of the mean frequency over [t0, t1): mean(omega) / mean(omega_true) - 1.
inline double mean_frequency_error(const std::vector<Scored>& s, double t0, double t1) {
  double est = 0.0, truth = 0.0;
  for (const Scored& x : s) {
    if (x.t_s < t0 || x.t_s >= t1 || x.omega_true_rad_s <= 0.0) continue;
    est += x.omega_rad_s;
    truth += x.omega_true_rad_s;
  }
  return truth > 0.0 ? est / truth - 1.0 : std::nan("");
}

/// Per-step RMS phase error after the heel strike `strikes[first]`: entry k - 1 covers step k,
/// [strikes[first + k - 1], strikes[first + k]), for k = 1 .. the last complete step.
inline std::vector<double> step_rms_after(const std::vector<Scored>& s,
                                          const std::vector<double>& strikes, std::size_t first) {
  std::vector<double> out;
  for (std::size_t k = first + 1; k < strikes.size(); ++k) {
    out.push_back(rms_phase_error(s, strikes[k - 1], strikes[k]));
  }
  return out;
}

/// Steps needed to re-lock after the heel strike `strikes[change]` (the first one at the new
/// cadence): the smallest k such that the RMS phase error over the `window` steps from
/// strikes[change + k] on is below `limit` -- the same criterion as at steady cadence (an RMS
/// bound over whole steps), applied from k steps after the change. A large value when no such
/// k exists in the data.
inline std::size_t steps_to_relock(const std::vector<Scored>& s, const std::vector<double>& strikes,
                                   std::size_t change, std::size_t window, double limit) {
  for (std::size_t k = 0; change + k + window < strikes.size(); ++k) {
    if (rms_phase_error(s, strikes[change + k], strikes[change + k + window]) < limit) return k;
  }
  return 1000;
}

/// Time after t0 from which every sample's largest |phase error| stays below `limit` (up to
/// the last sample before t1); t1 - t0 if the last one is not.
inline double time_to_stay_below(const std::vector<Scored>& s, double t0, double t1, double limit) {
  double last_bad = t0;
  for (const Scored& x : s) {
    if (x.t_s >= t0 && x.t_s < t1 && x.max_abs_error() >= limit) last_bad = x.t_s;
  }
  return last_bad - t0;
}

/// Index of the first heel strike at or after t; strikes.size() if none.
inline std::size_t first_strike_at_or_after(const std::vector<double>& strikes, double t) {
  return static_cast<std::size_t>(std::lower_bound(strikes.begin(), strikes.end(), t) -
                                  strikes.begin());
}

}  // namespace exo::gait::testing
