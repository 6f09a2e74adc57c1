#pragma once
/// Every IDL type of the system as text: one JSON object per sample (`exo_monitor echo --json`)
/// or indented `field: value` lines for a person. The fields are walked once per type
/// (describe()); the two writers only differ in how they print them. Not real-time safe.

#include <cstdint>
#include <string>
#include <vector>

#include "exo_types/cycle_record.h"
#include "exo_types/desired_trajectory.h"
#include "exo_types/gait_phase.h"
#include "exo_types/intent_estimate.h"
#include "exo_types/intent_model.h"
#include "exo_types/joint_command.h"
#include "exo_types/policy.h"
#include "exo_types/sensor_frame.h"
#include "exo_types/service_status.h"

namespace exo::monitor {

/// Receives the fields of a sample in IDL order.
class FieldWriter {
 public:
  virtual ~FieldWriter() = default;
  virtual void real(const char* name, double v) = 0;
  virtual void integer(const char* name, long long v) = 0;
  virtual void unsigned_integer(const char* name, unsigned long long v) = 0;
  virtual void boolean(const char* name, bool v) = 0;
  virtual void text(const char* name, const std::string& v) = 0;
  virtual void reals(const char* name, const double* v, std::size_t n) = 0;
  virtual void unsigned_integers(const char* name, const std::vector<unsigned long long>& v) = 0;
  virtual void booleans(const char* name, const bool* v, std::size_t n) = 0;
  /// A nested struct (`name` non-null) or an element of an array of structs (`name` null).
  virtual void begin_struct(const char* name) = 0;
  virtual void end_struct() = 0;
  virtual void begin_list(const char* name) = 0;
  virtual void end_list() = 0;
};

/// One JSON object on one line; non-finite numbers become null (JSON has none).
class JsonWriter final : public FieldWriter {
 public:
  JsonWriter();
  void real(const char* name, double v) override;
  void integer(const char* name, long long v) override;
  void unsigned_integer(const char* name, unsigned long long v) override;
  void boolean(const char* name, bool v) override;
  void text(const char* name, const std::string& v) override;
  void reals(const char* name, const double* v, std::size_t n) override;
  void unsigned_integers(const char* name, const std::vector<unsigned long long>& v) override;
  void booleans(const char* name, const bool* v, std::size_t n) override;
  void begin_struct(const char* name) override;
  void end_struct() override;
  void begin_list(const char* name) override;
  void end_list() override;
  /// The object, closed.
  std::string str() const;

 private:
  void key(const char* name);
  std::string out_;
  std::vector<bool> first_;  // per open level: nothing written in it yet
};

/// Indented `name: value` lines. Arrays longer than `max_values` are cut, saying how many
/// values there are (an IntentModel carries 10 000-value factors).
class TextWriter final : public FieldWriter {
 public:
  explicit TextWriter(std::size_t max_values = 16) : max_values_(max_values) {}
  void real(const char* name, double v) override;
  void integer(const char* name, long long v) override;
  void unsigned_integer(const char* name, unsigned long long v) override;
  void boolean(const char* name, bool v) override;
  void text(const char* name, const std::string& v) override;
  void reals(const char* name, const double* v, std::size_t n) override;
  void unsigned_integers(const char* name, const std::vector<unsigned long long>& v) override;
  void booleans(const char* name, const bool* v, std::size_t n) override;
  void begin_struct(const char* name) override;
  void end_struct() override;
  void begin_list(const char* name) override;
  void end_list() override;
  const std::string& str() const { return out_; }

 private:
  void line(const char* name, const std::string& value);
  std::string out_;
  int depth_ = 0;
  std::vector<std::size_t> list_index_;  // per open list: index of the next element
  std::size_t max_values_;
};

const char* to_string(exo::ServiceState s);
const char* to_string(exo::ControlMode m);
const char* to_string(exo::GaitState s);

void describe(const exo::SensorFrame& s, FieldWriter& w);
void describe(const exo::GaitPhase& s, FieldWriter& w);
void describe(const exo::IntentEstimate& s, FieldWriter& w);
void describe(const exo::DesiredTrajectory& s, FieldWriter& w);
void describe(const exo::JointCommand& s, FieldWriter& w);
void describe(const exo::Policy& s, FieldWriter& w);
void describe(const exo::CycleRecord& s, FieldWriter& w);
void describe(const exo::IntentModel& s, FieldWriter& w);
void describe(const exo::ServiceStatus& s, FieldWriter& w);

/// The sample as one JSON line (no newline) or as text lines.
template <typename T>
std::string to_json(const T& sample) {
  JsonWriter w;
  describe(sample, w);
  return w.str();
}
template <typename T>
std::string to_text(const T& sample) {
  TextWriter w;
  describe(sample, w);
  return w.str();
}

}  // namespace exo::monitor
