// DiffMcap: two logs alike message by message, or the first place where they are not (a byte,
// a time, a message more or less, a channel), with ignored topics and metadata only noted.
#include "ace/io/mcap_diff.hpp"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "ace/io/mcap_writer.hpp"

namespace ace::io {
namespace {

using ::testing::HasSubstr;

std::filesystem::path TempPath(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("ace_mcap_diff_test_" + std::to_string(::getpid()) + "_" + name);
}

struct LogSpec {
  int messages = 20;                // alternating /a and /b, 1 ms apart, 4 bytes each
  int changed_message = -1;         // this one's byte 2 is different
  int late_message = -1;            // this one is logged 1 ns later
  bool extra_topic = false;         // a /c channel with one message at the end
  std::string config = "gate: 30";  // metadata
};

std::filesystem::path Write(const std::string& name, const LogSpec& spec) {
  const auto path = TempPath(name);
  McapWriter w(path);
  const std::uint16_t schema = w.AddSchema("Bytes", "jsonschema", {});
  const std::uint16_t a = w.AddChannel(schema, "/a", "raw");
  const std::uint16_t b = w.AddChannel(schema, "/b", "raw");
  for (int i = 0; i < spec.messages; ++i) {
    std::vector<std::byte> data{std::byte{1}, std::byte{2}, std::byte(i), std::byte{4}};
    if (i == spec.changed_message) data[2] = std::byte{0xFF};
    const std::uint64_t t =
        1'000'000ull * static_cast<std::uint64_t>(i) + (i == spec.late_message ? 1 : 0);
    w.Write(i % 2 == 0 ? a : b, t, t, data);
  }
  if (spec.extra_topic) {
    const std::uint16_t c = w.AddChannel(schema, "/c", "raw");
    w.Write(c, 99'000'000, 99'000'000, std::vector<std::byte>{std::byte{7}});
  }
  w.AddMetadata("ace.config", {{"yaml", spec.config}});
  w.Close();
  return path;
}

class McapDiff : public ::testing::Test {
 protected:
  void TearDown() override {
    for (const auto& p : paths_)
      std::filesystem::remove(p);
  }
  std::filesystem::path Log(const LogSpec& spec) {
    paths_.push_back(Write(std::to_string(paths_.size()) + ".mcap", spec));
    return paths_.back();
  }
  std::vector<std::filesystem::path> paths_;
};

TEST_F(McapDiff, IdenticalLogsAreAlikeEveryMessage) {
  const McapDifference d = DiffMcap(Log({}), Log({}));
  EXPECT_TRUE(d.identical) << d.what;
  EXPECT_EQ(d.compared, 20u);
  EXPECT_TRUE(d.what.empty());
  EXPECT_TRUE(d.notes.empty());
}

TEST_F(McapDiff, AChangedByteIsFoundWithItsTopicIndexAndOffset) {
  LogSpec changed;
  changed.changed_message = 13;
  const McapDifference d = DiffMcap(Log({}), Log(changed));
  EXPECT_FALSE(d.identical);
  EXPECT_EQ(d.compared, 13u);
  EXPECT_THAT(d.what, HasSubstr("message 13: /b #6 at 0.013000000 s"));
  EXPECT_THAT(d.what, HasSubstr("first different byte at offset 2"));
  ASSERT_TRUE(d.a && d.b);
  EXPECT_EQ(d.a->data[2], std::byte{13});
  EXPECT_EQ(d.b->data[2], std::byte{0xFF});
  EXPECT_EQ(d.b->schema, "Bytes");
}

TEST_F(McapDiff, ADifferentTimeIsADifference) {
  LogSpec late;
  late.late_message = 4;
  const McapDifference d = DiffMcap(Log({}), Log(late));
  EXPECT_FALSE(d.identical);
  EXPECT_THAT(d.what, HasSubstr("log time 0.004000000 s in A, 0.004000001 s in B"));
}

TEST_F(McapDiff, ALogThatEndsFirstIsADifference) {
  LogSpec shorter;
  shorter.messages = 15;
  const auto full = Log({});
  const auto cut = Log(shorter);
  McapDifference d = DiffMcap(full, cut);
  EXPECT_FALSE(d.identical);
  EXPECT_EQ(d.compared, 15u);
  EXPECT_THAT(d.what, HasSubstr("B has ended; A goes on with /b #7"));
  EXPECT_TRUE(d.a && !d.b);
  d = DiffMcap(cut, full);
  EXPECT_THAT(d.what, HasSubstr("A has ended; B goes on with /b #7"));
}

TEST_F(McapDiff, AChannelInOneLogOnlyIsADifferenceUnlessIgnored) {
  LogSpec extra;
  extra.extra_topic = true;
  const auto plain = Log({});
  const auto more = Log(extra);
  const McapDifference d = DiffMcap(plain, more);
  EXPECT_FALSE(d.identical);
  EXPECT_THAT(d.what, HasSubstr("channel /c (Bytes, raw) only in B"));
  const McapDifference ignored = DiffMcap(plain, more, {"/c"});
  EXPECT_TRUE(ignored.identical) << ignored.what;
  EXPECT_EQ(ignored.compared, 20u);
}

TEST_F(McapDiff, DifferentMetadataIsNotedOnly) {
  LogSpec other;
  other.config = "gate: 5";
  const McapDifference d = DiffMcap(Log({}), Log(other));
  EXPECT_TRUE(d.identical);
  EXPECT_THAT(d.notes, ::testing::ElementsAre(HasSubstr("metadata 'ace.config' differs")));
}

TEST_F(McapDiff, AFileThatIsNotMcapIsAClearError) {
  const auto text = TempPath("not.mcap");
  paths_.push_back(text);
  { std::ofstream(text) << "hello"; }
  EXPECT_THROW(DiffMcap(text, Log({})), std::runtime_error);
}

}  // namespace
}  // namespace ace::io
