// The exo recording file: what is written reads back byte for byte, a cut end is reported
// with everything before it kept, and files that are not recordings are refused by name.

#include "recording.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "topic_list.hpp"

namespace exo::record {
namespace {

std::string temp(const char* name) { return ::testing::TempDir() + "/" + name; }

std::vector<Record> three_records() {
  std::vector<Record> out(3);
  out[0] = {0, 100, -5, {0x00, 0x01, 0x02}};
  out[1] = {1, 200, 7, {}};
  out[2] = {0, 300, 9, std::vector<std::uint8_t>(70'000, 0xAB)};
  return out;
}

void write_file(const std::string& path) {
  RecordingWriter w = RecordingWriter::create(
      path, {{"exo/SensorFrame", "exo::SensorFrame"}, {"exo/Policy", "exo::Policy"}});
  for (const Record& r : three_records()) ASSERT_TRUE(w.append(r));
  ASSERT_TRUE(w.flush());
  EXPECT_EQ(w.records(), 3u);
}

TEST(Recording, WhatIsWrittenReadsBackInOrder) {
  const std::string path = temp("exo_recording_roundtrip.exorec");
  write_file(path);
  RecordingReader r = RecordingReader::open(path);
  ASSERT_EQ(r.topics().size(), 2u);
  EXPECT_EQ(r.topics()[1].name, "exo/Policy");
  EXPECT_EQ(r.topics()[1].type, "exo::Policy");
  for (const Record& want : three_records()) {
    const std::optional<Record> got = r.next();
    ASSERT_TRUE(got.has_value());
    EXPECT_EQ(got->topic, want.topic);
    EXPECT_EQ(got->received_ns, want.received_ns);
    EXPECT_EQ(got->source_timestamp_ns, want.source_timestamp_ns);
    EXPECT_EQ(got->payload, want.payload);
  }
  EXPECT_FALSE(r.next().has_value());
  EXPECT_EQ(r.damaged(), "") << "a clean end";
}

TEST(Recording, ACutLastRecordIsReportedAndTheOthersKept) {
  const std::string path = temp("exo_recording_cut.exorec");
  write_file(path);
  const auto size = std::filesystem::file_size(path);
  std::filesystem::resize_file(path, size - 10);  // a recorder killed while writing
  RecordingReader r = RecordingReader::open(path);
  ASSERT_TRUE(r.next().has_value());
  ASSERT_TRUE(r.next().has_value());
  EXPECT_FALSE(r.next().has_value());
  EXPECT_NE(r.damaged().find("cut short"), std::string::npos) << r.damaged();
  EXPECT_NE(r.damaged().find(std::to_string(24 + 70'000 - 10) + " bytes left"), std::string::npos)
      << r.damaged();
  std::filesystem::resize_file(path, size - 70'000 - 24 - 10);  // inside the second's head
  RecordingReader r2 = RecordingReader::open(path);
  ASSERT_TRUE(r2.next().has_value());
  EXPECT_FALSE(r2.next().has_value());
  EXPECT_NE(r2.damaged().find("cut short"), std::string::npos) << r2.damaged();
}

TEST(Recording, ADamagedRecordHeadStopsTheReadingAndSaysWhere) {
  const std::string path = temp("exo_recording_damaged.exorec");
  write_file(path);
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    // The first record starts after the header: 8 + 4 + 4 + (2 + 15 + 2 + 16) + (2 + 10 + 2 + 11).
    f.seekp(8 + 4 + 4 + 35 + 25);
    const std::uint32_t bad_topic = 7;
    f.write(reinterpret_cast<const char*>(&bad_topic), sizeof bad_topic);
  }
  RecordingReader r = RecordingReader::open(path);
  EXPECT_FALSE(r.next().has_value());
  EXPECT_NE(r.damaged().find("damaged record at byte 76 (topic 7"), std::string::npos)
      << r.damaged();
}

TEST(Recording, FilesThatAreNotRecordingsAreRefusedByName) {
  const std::string text = temp("exo_recording_not.txt");
  std::ofstream(text) << "hello, I am a text file\n";
  try {
    (void)RecordingReader::open(text);
    ADD_FAILURE() << "a text file was taken for a recording";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("is not an exo recording"), std::string::npos) << e.what();
  }
  const std::string v2 = temp("exo_recording_v2.exorec");
  {
    std::ofstream f(v2, std::ios::binary);
    f.write(kMagic, sizeof kMagic);
    const std::uint32_t version = 2, topics = 0;
    f.write(reinterpret_cast<const char*>(&version), 4);
    f.write(reinterpret_cast<const char*>(&topics), 4);
  }
  try {
    (void)RecordingReader::open(v2);
    ADD_FAILURE() << "version 2 was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("is version 2; this build reads version 1"),
              std::string::npos)
        << e.what();
  }
  try {
    (void)RecordingReader::open(temp("exo_recording_missing.exorec"));
    ADD_FAILURE() << "a missing file was opened";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open recording"), std::string::npos) << e.what();
  }
}

TEST(TopicList, ShortAndFullNamesOnceEachAndUnknownOnesNamed) {
  const auto t = parse_topics(split_list("SensorFrame, exo/SensorFrame,JointCommand"), "f", "k");
  ASSERT_EQ(t.size(), 2u);
  EXPECT_STREQ(t[0]->name, "exo/SensorFrame");
  EXPECT_STREQ(t[1]->name, "exo/JointCommand");
  try {
    (void)parse_topics({"Nope"}, "<command line>", "--topics");
    ADD_FAILURE();
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("--topics: 'Nope' is not a topic"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW((void)parse_topics(split_list(" , "), "f", "k"), config::ConfigError);
}

}  // namespace
}  // namespace exo::record
