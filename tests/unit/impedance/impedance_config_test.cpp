// exo_impedance's configuration: the shipped deploy/config/impedance.yaml loads with no unknown
// key, its `control:` section is control_defaults.yaml's, and bad values name their key.
#include <gtest/gtest.h>

#include <string>

#include <yaml-cpp/yaml.h>

#include "config/config.hpp"
#include "impedance_core.hpp"
#include "service/runner.hpp"

namespace exo::impedance {
namespace {

std::string source_path(const std::string& relative) {
  return std::string(EXO_SOURCE_DIR) + "/" + relative;
}

ImpedanceConfig load(const std::string& text) {
  const config::Document doc = config::Document::from_string(text, "test.yaml");
  ImpedanceConfig c = ImpedanceConfig::from_config(doc.root());
  doc.finish();
  return c;
}

std::string error_of(const std::string& text) {
  try {
    (void)load(text);
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ImpedanceConfig, ShippedFileLoadsWithNoUnknownKeyAndKeepsTheCodeDefaults) {
  const config::Document doc =
      config::Document::load_file(source_path("deploy/config/impedance.yaml"));
  (void)service::CommonConfig::from_config(doc.root(), "exo_impedance");
  const ImpedanceConfig c = ImpedanceConfig::from_config(doc.root());
  doc.finish();
  const ImpedanceConfig d;
  EXPECT_EQ(c.trajectory_wait_ns, d.trajectory_wait_ns);
  EXPECT_EQ(c.max_trajectory_age_cycles, d.max_trajectory_age_cycles);
  EXPECT_EQ(c.frame_wait_ns, d.frame_wait_ns);
  EXPECT_EQ(c.max_frame_age_cycles, d.max_frame_age_cycles);
  EXPECT_EQ(c.sensor_timeout_ns, d.sensor_timeout_ns);
  EXPECT_EQ(c.control.controller, control::ControlMode::kImpedance);
  EXPECT_NO_THROW(c.control.validate());
}

TEST(ImpedanceConfig, ShippedControlSectionIsThatOfControlDefaults) {
  // Parsed YAML (comments gone) of both `control:` sections, compared as text.
  const YAML::Node a = YAML::LoadFile(source_path("deploy/config/impedance.yaml"))["control"];
  const YAML::Node b =
      YAML::LoadFile(source_path("deploy/config/control_defaults.yaml"))["control"];
  ASSERT_TRUE(a.IsMap());
  ASSERT_TRUE(b.IsMap());
  EXPECT_EQ(YAML::Dump(a), YAML::Dump(b))
      << "deploy/config/impedance.yaml and control_defaults.yaml disagree on control:";
}

TEST(ImpedanceConfig, EmptyDocumentGivesTheDefaults) {
  const ImpedanceConfig c = load("{}");
  EXPECT_EQ(c.trajectory_wait_ns, 500'000);
  EXPECT_EQ(c.max_trajectory_age_cycles, 3u);
  EXPECT_EQ(c.frame_wait_ns, 100'000);
  EXPECT_EQ(c.max_frame_age_cycles, 2u);
  EXPECT_EQ(c.sensor_timeout_ns, 10'000'000);
}

TEST(ImpedanceConfig, ReadsEveryKey) {
  const ImpedanceConfig c = load(
      "impedance: {trajectory_wait_us: 400, max_trajectory_age_cycles: 5, frame_wait_us: 50,\n"
      "            max_frame_age_cycles: 1, sensor_timeout_ms: 25}\n"
      "control: {controller: sac, torque_limit_nm: {hip: 30, knee: 20}}\n");
  EXPECT_EQ(c.trajectory_wait_ns, 400'000);
  EXPECT_EQ(c.max_trajectory_age_cycles, 5u);
  EXPECT_EQ(c.frame_wait_ns, 50'000);
  EXPECT_EQ(c.max_frame_age_cycles, 1u);
  EXPECT_EQ(c.sensor_timeout_ns, 25'000'000);
  EXPECT_EQ(c.control.controller, control::ControlMode::kSac);
  EXPECT_DOUBLE_EQ(c.control.torque_limit_nm(0), 30.0);
  EXPECT_DOUBLE_EQ(c.control.torque_limit_nm(1), 20.0);
}

TEST(ImpedanceConfig, WaitOfAWholePeriodIsRefusedNamingTheKey) {
  const std::string e = error_of("impedance: {trajectory_wait_us: 1000}\n");
  EXPECT_NE(e.find("impedance.trajectory_wait_us"), std::string::npos) << e;
  EXPECT_NE(e.find("starves exo_can_io"), std::string::npos) << e;
}

TEST(ImpedanceConfig, BadValuesAndUnknownKeysNameTheirKey) {
  EXPECT_NE(error_of("impedance: {sensor_timeout_ms: 1.5}\n").find("impedance.sensor_timeout_ms"),
            std::string::npos);
  EXPECT_NE(error_of("impedance: {max_trajectory_age_cycles: 16}\n")
                .find("impedance.max_trajectory_age_cycles"),
            std::string::npos);
  EXPECT_NE(error_of("impedance: {frame_wait_us: -1}\n").find("impedance.frame_wait_us"),
            std::string::npos);
  EXPECT_NE(error_of("impedance: {wait_us: 300}\n").find("impedance.wait_us"), std::string::npos);
  EXPECT_NE(error_of("control: {controller: hold}\n").find("control.controller"),
            std::string::npos);
}

}  // namespace
}  // namespace exo::impedance
