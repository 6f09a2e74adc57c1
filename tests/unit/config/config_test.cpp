#include "config/config.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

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

// A service file and its site file in a directory of the test's own.
class SiteFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("exo_config_site_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  // Loads `service` (which names site.yaml) as Sample and expects a ConfigError; returns it.
  ConfigError load_error(const std::string& service_text, const std::string& site_text) {
    write("site.yaml", site_text);
    const std::string file = write("service.yaml", service_text);
    try {
      Document doc = Document::load_file(file);
      (void)Sample::from_config(doc.root());
      doc.finish();
    } catch (const ConfigError& e) {
      return e;
    }
    ADD_FAILURE() << "no error for:\n" << service_text << "--- site:\n" << site_text;
    return ConfigError("", "", "");
  }
  std::filesystem::path dir_;
};

TEST_F(SiteFile, FillsInWhatTheServiceFileLeavesOutAndMergesSections) {
  write("site.yaml", "rate_hz: 1000\ninner: {gain: 2.5}\n");
  Document doc =
      Document::load_file(write("service.yaml", "site: site.yaml\nname: x\ninner: {}\n"));
  const Sample s = Sample::from_config(doc.root());
  doc.finish();
  EXPECT_EQ(s.rate_hz, 1000);
  EXPECT_EQ(s.name, "x");
  EXPECT_DOUBLE_EQ(s.inner.gain, 2.5);
  // The same value in both files is allowed (a site file written after the services').
  write("site.yaml", "rate_hz: 1000\n");
  Document same =
      Document::load_file(write("service.yaml", "site: site.yaml\nname: x\nrate_hz: 1000\n"));
  EXPECT_EQ(Sample::from_config(same.root()).rate_hz, 1000);
}

TEST_F(SiteFile, AValueSetInBothFilesDifferentlyIsRefusedNamingTheKeyAndBothFiles) {
  const ConfigError e = load_error("site: site.yaml\nname: x\ninner: {gain: 1.0}\n",
                                   "rate_hz: 1000\ninner: {gain: 2.5}\n");
  EXPECT_EQ(e.key_path(), "inner.gain");
  EXPECT_NE(e.file().find("service.yaml"), std::string::npos) << e.what();
  EXPECT_NE(std::string(e.what()).find("site.yaml"), std::string::npos) << e.what();
}

TEST_F(SiteFile, ErrorsAboutTheSiteFilesValuesNameTheSiteFile) {
  const ConfigError range = load_error("site: site.yaml\nname: x\n", "rate_hz: 0\n");
  EXPECT_EQ(range.key_path(), "rate_hz");
  EXPECT_NE(range.file().find("site.yaml"), std::string::npos) << range.what();
  const ConfigError nested =
      load_error("site: site.yaml\nname: x\nrate_hz: 10\n", "inner: {gain: -1}\n");
  EXPECT_EQ(nested.key_path(), "inner.gain");
  EXPECT_NE(nested.file().find("site.yaml"), std::string::npos) << nested.what();
  const ConfigError unknown =
      load_error("site: site.yaml\nname: x\nrate_hz: 10\n", "inner: {gian: 1}\n");
  EXPECT_EQ(unknown.key_path(), "inner.gian");
  EXPECT_NE(unknown.file().find("site.yaml"), std::string::npos) << unknown.what();
}

TEST_F(SiteFile, AMissingOrNestedSiteFileIsAnErrorOnTheSiteKey) {
  const std::string file = write("service.yaml", "site: no_such_site.yaml\nname: x\n");
  try {
    (void)Document::load_file(file);
    FAIL() << "a missing site file was accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key_path(), "site");
    EXPECT_NE(std::string(e.what()).find("no_such_site.yaml"), std::string::npos) << e.what();
  }
  const ConfigError nested = load_error("site: site.yaml\nname: x\n", "site: other.yaml\n");
  EXPECT_EQ(nested.key_path(), "site");
  EXPECT_NE(nested.file().find("site.yaml"), std::string::npos) << nested.what();
}

}  // namespace
}  // namespace exo::config
