#include "sim/ground_truth_log.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace exo::sim {

namespace {

constexpr std::size_t kFileBufferBytes = 1 << 20;
// 35 fields of at most ~16 characters each fit with a wide margin.
constexpr std::size_t kRowBytes = 2048;

int put_vector(char* out, std::size_t room, const JointVector& v) noexcept {
  return std::snprintf(out, room, ",%.9g,%.9g,%.9g,%.9g", v(0), v(1), v(2), v(3));
}

}  // namespace

std::string GroundTruthLog::header() {
  std::string h = "time_s";
  const auto joints = [&h](const char* prefix, const char* unit) {
    for (std::string_view name : kJointNames) {
      h += ',';
      h += prefix;
      h += name;
      h += unit;
    }
  };
  const auto legs = [&h](const char* prefix, const char* unit) {
    for (std::string_view name : kLegNames) {
      h += ',';
      h += prefix;
      h += name;
      h += unit;
    }
  };
  joints("exo_q_", "_rad");
  joints("pilot_q_", "_rad");
  joints("exo_qd_", "_rad_s");
  joints("tau_applied_", "_nm");
  joints("cuff_force_", "_n");
  legs("gait_phase_", "_rad");
  legs("heel_contact_", "");
  legs("toe_contact_", "");
  joints("pilot_qi_", "_rad");
  joints("tau_command_", "_nm");
  h += ",mono_ns,syncs,sync_counter,last_torque_sync";
  return h;
}

GroundTruthLog GroundTruthLog::open(const std::string& path) {
  GroundTruthLog log;
  log.file_.reset(std::fopen(path.c_str(), "w"));
  if (!log.file_) {
    throw std::runtime_error("cannot open ground-truth log '" + path +
                             "': " + std::strerror(errno));
  }
  log.buffer_ = std::make_unique<char[]>(kFileBufferBytes);
  std::setvbuf(log.file_.get(), log.buffer_.get(), _IOFBF, kFileBufferBytes);
  const std::string h = header() + "\n";
  if (std::fputs(h.c_str(), log.file_.get()) < 0) {
    throw std::runtime_error("cannot write ground-truth log '" + path +
                             "': " + std::strerror(errno));
  }
  return log;
}

bool GroundTruthLog::write(const GroundTruth& t) noexcept {
  if (!file_) return false;
  char row[kRowBytes];
  std::size_t used = 0;
  const auto add = [&](int n) {
    if (n > 0) used = std::min(kRowBytes - 1, used + static_cast<std::size_t>(n));
  };
  add(std::snprintf(row, kRowBytes, "%.9g", t.time_s));
  add(put_vector(row + used, kRowBytes - used, t.exo_q_rad));
  add(put_vector(row + used, kRowBytes - used, t.pilot_q_rad));
  add(put_vector(row + used, kRowBytes - used, t.exo_qd_rad_s));
  add(put_vector(row + used, kRowBytes - used, t.torque_applied_nm));
  add(put_vector(row + used, kRowBytes - used, t.interaction_force_n));
  add(std::snprintf(row + used, kRowBytes - used, ",%.9g,%.9g,%d,%d,%d,%d", t.gait_phase_rad[0],
                    t.gait_phase_rad[1], t.heel_contact[0] ? 1 : 0, t.heel_contact[1] ? 1 : 0,
                    t.toe_contact[0] ? 1 : 0, t.toe_contact[1] ? 1 : 0));
  add(put_vector(row + used, kRowBytes - used, t.pilot_intended_q_rad));
  add(put_vector(row + used, kRowBytes - used, t.torque_command_nm));
  add(std::snprintf(
      row + used, kRowBytes - used, ",%lld,%llu,%u,%llu", static_cast<long long>(t.mono_ns),
      static_cast<unsigned long long>(t.sync_count), static_cast<unsigned>(t.sync_counter),
      static_cast<unsigned long long>(t.last_torque_sync)));
  row[used++] = '\n';
  if (std::fwrite(row, 1, used, file_.get()) != used) return false;
  ++rows_;
  return true;
}

bool GroundTruthLog::flush() noexcept { return file_ && std::fflush(file_.get()) == 0; }

}  // namespace exo::sim
