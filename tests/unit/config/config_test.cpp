#include "config/config.hpp"

#include <gtest/gtest.h>

namespace exo::config {
namespace {

struct Inner {
  double gain = 1.0;
  static Inner from_config(const Node& n) {
    Inner v;
    v.gain = n.get_or_in("gain", v.gain, 0.0, 10.0);
    return v;
  }
};

struct Sample {
  int rate_hz = 0;
  std::string name;
  bool enabled = false;
  Inner inner;
  enum class Mode { kA, kB } mode = Mode::kA;
  static Sample from_config(const Node& n) {
    Sample v;
    v.rate_hz = n.get_in("rate_hz", 1, 10000);
    v.name = n.get<std::string>("name");
    v.enabled = n.get_or("enabled", false);
    if (auto c = n.child_if("inner")) v.inner = Inner::from_config(*c);
    v.mode = n.get_enum_or("mode", Mode::kA, {{"a", Mode::kA}, {"b", Mode::kB}});
    return v;
  }
};

Sample load(const std::string& text) {
  Document doc = Document::from_string(text, "test.yaml");
  Sample s = Sample::from_config(doc.root());
  doc.finish();
  return s;
}

TEST(Config, LoadsValidDocumentWithDefaults) {
  const Sample s = load("rate_hz: 1000\nname: x\ninner: {gain: 2.5}\nmode: b\n");
  EXPECT_EQ(s.rate_hz, 1000);
  EXPECT_EQ(s.name, "x");
  EXPECT_FALSE(s.enabled);
  EXPECT_DOUBLE_EQ(s.inner.gain, 2.5);
  EXPECT_EQ(s.mode, Sample::Mode::kB);
}

struct BadCase {
  const char* label;
  const char* yaml;
  const char* key_path;
  const char* problem_part;
};

class ConfigRejects : public ::testing::TestWithParam<BadCase> {};

TEST_P(ConfigRejects, NamesKeyAndProblem) {
  const BadCase& c = GetParam();
  try {
    load(c.yaml);
    FAIL() << "accepted " << c.label;
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key_path(), c.key_path) << e.what();
    EXPECT_NE(std::string(e.what()).find(c.problem_part), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("config error: test.yaml: ", 0), 0u) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << "must be one line";
  }
}

INSTANTIATE_TEST_SUITE_P(
    AllKinds, ConfigRejects,
    ::testing::Values(
        BadCase{"unknown top key", "rate_hz: 5\nname: x\nbogus: 1\n", "bogus", "unknown key"},
        BadCase{"unknown nested key", "rate_hz: 5\nname: x\ninner: {gian: 1}\n", "inner.gian",
                "unknown key"},
        BadCase{"wrong type int", "rate_hz: fast\nname: x\n", "rate_hz", "expected an integer"},
        BadCase{"fraction for int", "rate_hz: 1.5\nname: x\n", "rate_hz", "expected an integer"},
        BadCase{"wrong type bool", "rate_hz: 5\nname: x\nenabled: maybe\n", "enabled",
                "expected true or false"},
        BadCase{"map for scalar", "rate_hz: {a: 1}\nname: x\n", "rate_hz", "got a map"},
        BadCase{"out of range", "rate_hz: 20000\nname: x\n", "rate_hz", "out of range"},
        BadCase{"nested out of range", "rate_hz: 5\nname: x\ninner: {gain: -1}\n", "inner.gain",
                "out of range"},
        BadCase{"bad enum", "rate_hz: 5\nname: x\nmode: c\n", "mode", "not one of: a, b"},
        BadCase{"missing required", "name: x\n", "rate_hz", "required key is missing"},
        BadCase{"misspelt required", "rat_hz: 5\nname: x\n", "rat_hz",
                "unknown key (did you mean 'rate_hz'? it is required)"},
        BadCase{"nan", "rate_hz: 5\nname: x\ninner: {gain: .nan}\n", "inner.gain", "finite"},
        BadCase{"bad syntax", "rate_hz: 5\nname: [x\n", "line 3", "bad YAML syntax"}),
    [](const auto& param_info) {
      std::string n = param_info.param.label;
      for (char& ch : n) {
        if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
      }
      return n;
    });

TEST(Config, UnreadableFileIsAnError) {
  try {
    Document::load_file("/nonexistent/dir/exo.yaml");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key_path(), "<file>");
    EXPECT_NE(std::string(e.what()).find("cannot read"), std::string::npos);
  }
}

TEST(Config, ListsCheckLengthAndItemType) {
  Document doc = Document::from_string("v: [1, 2, x]\n", "t.yaml");
  try {
    (void)doc.root().get_list<double>("v", 3, 3);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key_path(), "v[2]");
  }
  Document doc2 = Document::from_string("v: [1, 2]\n", "t.yaml");
  EXPECT_THROW((void)doc2.root().get_list<double>("v", 3, 3), ConfigError);
}

TEST(Config, UnknownKeyInsideListItemIsNamed) {
  Document doc = Document::from_string("drives:\n  - {id: 1}\n  - {id: 2, speed: 3}\n", "t.yaml");
  for (const Node& d : doc.root().children("drives")) (void)d.get<int>("id");
  try {
    doc.finish();
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key_path(), "drives[1].speed");
  }
}

}  // namespace
}  // namespace exo::config
