#include "sample_text.hpp"

#include <cmath>
#include <cstdio>

#include "core/json_number.hpp"

namespace exo::monitor {
namespace {

std::string quoted(const std::string& v) {
  std::string o = "\"";
  for (const char c : v) {
    if (c == '"' || c == '\\') {
      o += '\\';
      o += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
      o += b;
    } else {
      o += c;
    }
  }
  return o + "\"";
}

template <typename Array>
std::vector<unsigned long long> widen(const Array& a) {
  std::vector<unsigned long long> v;
  v.reserve(a.size());
  for (const auto x : a) v.push_back(static_cast<unsigned long long>(x));
  return v;
}

template <typename Array>
void reals_of(FieldWriter& w, const char* name, const Array& a) {
  w.reals(name, a.data(), a.size());
}

void stamps(FieldWriter& w, unsigned long long seq, long long source_stamp_ns) {
  w.unsigned_integer("seq", seq);
  w.integer("source_stamp_ns", source_stamp_ns);
}

}  // namespace

// ---- JsonWriter ----

JsonWriter::JsonWriter() : out_("{"), first_{true} {}

void JsonWriter::key(const char* name) {
  if (!first_.back()) out_ += ',';
  first_.back() = false;
  if (name != nullptr) out_ += quoted(name) + ":";
}

void JsonWriter::real(const char* name, double v) {
  key(name);
  out_ += json_number(v);
}
void JsonWriter::integer(const char* name, long long v) {
  key(name);
  out_ += std::to_string(v);
}
void JsonWriter::unsigned_integer(const char* name, unsigned long long v) {
  key(name);
  out_ += std::to_string(v);
}
void JsonWriter::boolean(const char* name, bool v) {
  key(name);
  out_ += v ? "true" : "false";
}
void JsonWriter::text(const char* name, const std::string& v) {
  key(name);
  out_ += quoted(v);
}
void JsonWriter::reals(const char* name, const double* v, std::size_t n) {
  key(name);
  out_ += '[';
  for (std::size_t i = 0; i < n; ++i) out_ += (i == 0 ? "" : ",") + json_number(v[i]);
  out_ += ']';
}
void JsonWriter::unsigned_integers(const char* name, const std::vector<unsigned long long>& v) {
  key(name);
  out_ += '[';
  for (std::size_t i = 0; i < v.size(); ++i) out_ += (i == 0 ? "" : ",") + std::to_string(v[i]);
  out_ += ']';
}
void JsonWriter::booleans(const char* name, const bool* v, std::size_t n) {
  key(name);
  out_ += '[';
  for (std::size_t i = 0; i < n; ++i)
    out_ += std::string(i == 0 ? "" : ",") + (v[i] ? "true" : "false");
  out_ += ']';
}
void JsonWriter::begin_struct(const char* name) {
  key(name);
  out_ += '{';
  first_.push_back(true);
}
void JsonWriter::end_struct() {
  out_ += '}';
  first_.pop_back();
}
void JsonWriter::begin_list(const char* name) {
  key(name);
  out_ += '[';
  first_.push_back(true);
}
void JsonWriter::end_list() {
  out_ += ']';
  first_.pop_back();
}
std::string JsonWriter::str() const { return out_ + "}"; }

// ---- TextWriter ----

void TextWriter::line(const char* name, const std::string& value) {
  out_.append(static_cast<std::size_t>(2 * depth_), ' ');
  if (name != nullptr) {
    out_ += name;
    out_ += ": ";
  }
  out_ += value;
  out_ += '\n';
}

void TextWriter::real(const char* name, double v) { line(name, json_number(v)); }
void TextWriter::integer(const char* name, long long v) { line(name, std::to_string(v)); }
void TextWriter::unsigned_integer(const char* name, unsigned long long v) {
  line(name, std::to_string(v));
}
void TextWriter::boolean(const char* name, bool v) { line(name, v ? "true" : "false"); }
void TextWriter::text(const char* name, const std::string& v) { line(name, quoted(v)); }
void TextWriter::reals(const char* name, const double* v, std::size_t n) {
  std::string s = "[";
  for (std::size_t i = 0; i < n && i < max_values_; ++i)
    s += (i == 0 ? "" : ", ") + json_number(v[i]);
  if (n > max_values_) s += ", ... (" + std::to_string(n) + " values)";
  line(name, s + "]");
}
void TextWriter::unsigned_integers(const char* name, const std::vector<unsigned long long>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size() && i < max_values_; ++i)
    s += (i == 0 ? "" : ", ") + std::to_string(v[i]);
  if (v.size() > max_values_) s += ", ... (" + std::to_string(v.size()) + " values)";
  line(name, s + "]");
}
void TextWriter::booleans(const char* name, const bool* v, std::size_t n) {
  std::string s = "[";
  for (std::size_t i = 0; i < n; ++i)
    s += std::string(i == 0 ? "" : ", ") + (v[i] ? "true" : "false");
  line(name, s + "]");
}
void TextWriter::begin_struct(const char* name) {
  if (name != nullptr) {
    line(name, "");
    out_.pop_back();  // "name: " without a value
    out_.pop_back();
    out_ += '\n';
  } else {
    // An element of a list: its index, as a person counts along.
    const std::size_t index = list_index_.empty() ? 0 : list_index_.back()++;
    line(nullptr, "- [" + std::to_string(index) + "]");
  }
  ++depth_;
}
void TextWriter::end_struct() { --depth_; }
void TextWriter::begin_list(const char* name) {
  line(name, "");
  out_.pop_back();
  out_.pop_back();
  out_ += '\n';
  list_index_.push_back(0);
  ++depth_;
}
void TextWriter::end_list() {
  list_index_.pop_back();
  --depth_;
}

// ---- enums ----

const char* to_string(exo::ServiceState s) {
  switch (s) {
    case exo::STATE_INIT:
      return "init";
    case exo::STATE_CONFIGURED:
      return "configured";
    case exo::STATE_ACTIVE:
      return "active";
    case exo::STATE_DEGRADED:
      return "degraded";
    case exo::STATE_SAFE:
      return "safe";
    case exo::STATE_FAULT:
      return "fault";
    case exo::STATE_STOPPING:
      return "stopping";
  }
  return "?";
}

const char* to_string(exo::ControlMode m) {
  switch (m) {
    case exo::MODE_ZERO_TORQUE:
      return "zero_torque";
    case exo::MODE_IMPEDANCE:
      return "impedance";
    case exo::MODE_SAC:
      return "sac";
    case exo::MODE_HOLD:
      return "hold";
    case exo::MODE_SAFE:
      return "safe";
  }
  return "?";
}

const char* to_string(exo::GaitState s) {
  switch (s) {
    case exo::GAIT_STANDING:
      return "standing";
    case exo::GAIT_WALKING:
      return "walking";
    case exo::GAIT_LOST:
      return "lost";
  }
  return "?";
}

// ---- the types, in IDL order ----

void describe(const exo::SensorFrame& s, FieldWriter& w) {
  stamps(w, s.seq(), s.source_stamp_ns());
  reals_of(w, "q_rad", s.q_rad());
  reals_of(w, "qd_rad_s", s.qd_rad_s());
  reals_of(w, "torque_measured_nm", s.torque_measured_nm());
  reals_of(w, "cuff_force_n", s.cuff_force_n());
  w.booleans("heel_contact", s.heel_contact().data(), s.heel_contact().size());
  w.booleans("toe_contact", s.toe_contact().data(), s.toe_contact().size());
  reals_of(w, "incline_rad", s.incline_rad());
  w.unsigned_integers("statusword", widen(s.statusword()));
  w.unsigned_integer("arrived_mask", s.arrived_mask());
}

void describe(const exo::GaitPhase& s, FieldWriter& w) {
  stamps(w, s.seq(), s.source_stamp_ns());
  reals_of(w, "phase_rad", s.phase_rad());
  w.real("omega_rad_s", s.omega_rad_s());
  reals_of(w, "amplitude", s.amplitude());
  w.unsigned_integer("step_count", s.step_count());
  w.unsigned_integer("heel_strike_mask", s.heel_strike_mask());
  w.text("state", to_string(s.state()));
}

void describe(const exo::IntentEstimate& s, FieldWriter& w) {
  stamps(w, s.seq(), s.source_stamp_ns());
  reals_of(w, "q_intent_rad", s.q_intent_rad());
  reals_of(w, "variance_rad2", s.variance_rad2());
  w.unsigned_integer("model_id", s.model_id());
}

void describe(const exo::DesiredTrajectory& s, FieldWriter& w) {
  stamps(w, s.seq(), s.source_stamp_ns());
  reals_of(w, "q_d_rad", s.q_d_rad());
  reals_of(w, "qd_d_rad_s", s.qd_d_rad_s());
  reals_of(w, "qdd_d_rad_s2", s.qdd_d_rad_s2());
  reals_of(w, "kp_nm_per_rad", s.kp_nm_per_rad());
  reals_of(w, "kd_nm_s_per_rad", s.kd_nm_s_per_rad());
  w.unsigned_integers("policy_id", widen(s.policy_id()));
  w.unsigned_integers("rollout_id", widen(s.rollout_id()));
}

void describe(const exo::JointCommand& s, FieldWriter& w) {
  stamps(w, s.seq(), s.source_stamp_ns());
  reals_of(w, "torque_nm", s.torque_nm());
  w.text("mode", to_string(s.mode()));
}

void describe(const exo::Policy& s, FieldWriter& w) {
  w.unsigned_integer("policy_id", s.policy_id());
  w.unsigned_integer("rollout_id", s.rollout_id());
  w.unsigned_integer("update_count", s.update_count());
  w.boolean("exploring", s.exploring());
  w.begin_list("joints");
  for (const exo::JointPolicy& j : s.joints()) {
    w.begin_struct(nullptr);
    reals_of(w, "shape_weights", j.shape_weights());
    reals_of(w, "gain_weights", j.gain_weights());
    w.real("goal_rad", j.goal_rad());
    reals_of(w, "shape_noise", j.shape_noise());
    reals_of(w, "gain_noise", j.gain_noise());
    w.real("goal_noise_rad", j.goal_noise_rad());
    w.end_struct();
  }
  w.end_list();
}

void describe(const exo::CycleRecord& s, FieldWriter& w) {
  w.unsigned_integer("policy_id", s.policy_id());
  w.unsigned_integer("rollout_id", s.rollout_id());
  w.unsigned_integer("cycle_index", s.cycle_index());
  w.unsigned_integer("leg", s.leg());
  w.integer("start_stamp_ns", s.start_stamp_ns());
  w.integer("duration_ns", s.duration_ns());
  w.unsigned_integer("first_seq", s.first_seq());
  w.unsigned_integer("last_seq", s.last_seq());
  w.unsigned_integer("missing_samples", s.missing_samples());
  w.begin_list("points");
  for (const exo::CyclePoint& p : s.points()) {
    w.begin_struct(nullptr);
    w.real("phase_rad", p.phase_rad());
    reals_of(w, "q_rad", p.q_rad());
    reals_of(w, "q_d_rad", p.q_d_rad());
    reals_of(w, "q_intent_rad", p.q_intent_rad());
    reals_of(w, "cuff_force_n", p.cuff_force_n());
    reals_of(w, "kp_nm_per_rad", p.kp_nm_per_rad());
    reals_of(w, "qdd_d_rad_s2", p.qdd_d_rad_s2());
    w.end_struct();
  }
  w.end_list();
}

void describe(const exo::IntentModel& s, FieldWriter& w) {
  w.unsigned_integer("model_id", s.model_id());
  w.unsigned_integer("input_dim", s.input_dim());
  w.unsigned_integer("num_inducing", s.num_inducing());
  w.begin_list("joints");
  for (const exo::JointIntentModel& j : s.joints()) {
    w.begin_struct(nullptr);
    reals_of(w, "input_mean", j.input_mean());
    reals_of(w, "input_scale", j.input_scale());
    w.real("output_mean_rad", j.output_mean_rad());
    reals_of(w, "length_scales", j.length_scales());
    w.real("signal_variance", j.signal_variance());
    w.real("noise_variance", j.noise_variance());
    reals_of(w, "inducing_inputs", j.inducing_inputs());
    reals_of(w, "alpha", j.alpha());
    reals_of(w, "l_m", j.l_m());
    reals_of(w, "l_q", j.l_q());
    w.end_struct();
  }
  w.end_list();
}

void describe(const exo::ServiceStatus& s, FieldWriter& w) {
  w.text("service", s.service().c_str());
  w.text("instance", s.instance().c_str());
  w.integer("stamp_ns", s.stamp_ns());
  w.text("state", to_string(s.state()));
  const exo::LoopStatistics& l = s.loop();
  w.begin_struct("loop");
  w.unsigned_integer("cycles", l.cycles());
  w.unsigned_integer("overruns", l.overruns());
  w.real("period_mean_us", l.period_mean_us());
  w.real("jitter_p99_us", l.jitter_p99_us());
  w.real("latency_p50_us", l.latency_p50_us());
  w.real("latency_p99_us", l.latency_p99_us());
  w.real("latency_p999_us", l.latency_p999_us());
  w.real("latency_max_us", l.latency_max_us());
  w.end_struct();
  w.unsigned_integer("deadline_misses", s.deadline_misses());
  w.unsigned_integer("seq_gaps", s.seq_gaps());
  w.unsigned_integer("samples_lost", s.samples_lost());
  w.unsigned_integer("rejected_samples", s.rejected_samples());
  w.unsigned_integer("liveliness_changes", s.liveliness_changes());
  w.begin_struct("counters");
  for (const exo::NamedCounter& c : s.counters()) w.unsigned_integer(c.name().c_str(), c.value());
  w.end_struct();
  w.text("message", s.message().c_str());
}

}  // namespace exo::monitor
