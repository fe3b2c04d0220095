// Tests of McapWriter and McapReader: round trips (zstd and uncompressed, one and many chunks,
// metadata, statistics), the layout of the written file checked by parsing its bytes here, apart
// from the reader (footer, summary, chunk and message indexes, CRCs), and the reader's recovery
// from files that are truncated, corrupted or not MCAP at all. All data comes from fixed seeds.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "ace/core/crc32.hpp"
#include "ace/io/mcap_reader.hpp"
#include "ace/io/mcap_writer.hpp"
#include "allocation_counter.hpp"

namespace {

namespace fs = std::filesystem;
namespace io = ace::io;

// McapReader and McapWriter also name test suites here, so those two are always io::-qualified.
using ace::core::Crc32;
using ace::io::McapChannel;
using ace::io::McapCompression;
using ace::io::McapMessage;
using ace::io::McapReadReport;
using ace::io::McapSchema;
using ace::io::McapStatistics;
using ace::io::McapWriterOptions;

using Bytes = std::vector<std::byte>;

std::span<const std::byte> AsBytes(std::string_view text) {
  return std::as_bytes(std::span(text.data(), text.size()));
}

// ---- Files

class TempDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("ace_mcap_test_" + std::to_string(::getpid()) + "_" +
                                        test->test_suite_name() + "_" + test->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code error;
    fs::remove_all(dir_, error);
  }
  fs::path Path(const std::string& name) const { return dir_ / name; }

  fs::path dir_;
};

// Suites named after what they test, sharing the temporary directory fixture.
class McapRoundTrip : public TempDirTest {};
class McapFile : public TempDirTest {};
class McapReader : public TempDirTest {};
class McapWriter : public TempDirTest {};

Bytes ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  Bytes bytes(fs::file_size(path));
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  return bytes;
}

void WriteBytes(const fs::path& path, std::span<const std::byte> bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
}

// ---- A log with three channels (two with schemas) and random messages

struct TestMessage {
  std::uint16_t channel_id;
  std::uint32_t sequence;
  std::uint64_t log_time;
  std::uint64_t publish_time;
  Bytes data;

  bool operator==(const TestMessage&) const = default;
};

struct TestLog {
  std::vector<TestMessage> messages;
  std::map<std::uint16_t, std::string> topics;
  std::map<std::string, std::string> config;
};

const std::map<std::string, std::string> kConfig = {
    {"config.yaml", "robot:\n  arm: {dof: 6}\nball: {radius_m: 0.02}\n"},
    {"git_sha", "0123456789abcdef"},
    {"run_id", "test-run"}};

// Writes `count` messages spread over three channels. Payload sizes vary from 0 to max_payload;
// half of each payload repeats so that zstd has something to compress.
TestLog WriteTestLog(const fs::path& path, const McapWriterOptions& options, std::size_t count,
                     std::uint32_t seed, std::size_t max_payload = 300) {
  TestLog log;
  io::McapWriter writer(path, options);
  const std::uint16_t ball_schema = writer.AddSchema("ace::msgs::BallState", "omgidl",
                                                     AsBytes("struct BallState { double x; };"));
  const std::uint16_t command_schema = writer.AddSchema(
      "ace::msgs::ArmCommand", "omgidl", AsBytes("struct ArmCommand { double q[6]; };"));
  const std::uint16_t ball = writer.AddChannel(ball_schema, "/ball/state", "cdr", {{"hz", "500"}});
  const std::uint16_t command = writer.AddChannel(command_schema, "/arm/command", "cdr");
  const std::uint16_t text = writer.AddChannel(0, "/log/text", "json");
  log.topics = {{ball, "/ball/state"}, {command, "/arm/command"}, {text, "/log/text"}};
  writer.AddMetadata("config", kConfig);
  log.config = kConfig;

  std::mt19937 random(seed);
  std::uniform_int_distribution<int> channel_pick(0, 2);
  std::uniform_int_distribution<std::size_t> size_pick(0, max_payload);
  std::uniform_int_distribution<int> byte_pick(0, 255);
  std::uniform_int_distribution<std::uint64_t> latency(0, 50'000);
  const std::uint16_t channel_ids[] = {ball, command, text};
  std::map<std::uint16_t, std::uint32_t> sequences;
  std::uint64_t time = 1'700'000'000'000'000'000ull;
  for (std::size_t i = 0; i < count; ++i) {
    TestMessage message;
    message.channel_id = channel_ids[channel_pick(random)];
    message.sequence = sequences[message.channel_id]++;
    time += 1'000'000 + latency(random);
    message.log_time = time;
    message.publish_time = time - latency(random);
    message.data.resize(size_pick(random));
    for (std::size_t b = 0; b < message.data.size(); ++b) {
      message.data[b] =
          b < message.data.size() / 2 ? std::byte{0x42} : static_cast<std::byte>(byte_pick(random));
    }
    writer.Write(message.channel_id, message.log_time, message.publish_time, message.data);
    log.messages.push_back(std::move(message));
  }
  EXPECT_EQ(writer.messages_written(), count);
  writer.Close();
  return log;
}

std::vector<TestMessage> ReadAll(io::McapReader& reader, std::string_view topic = {}) {
  std::vector<TestMessage> messages;
  const std::uint64_t delivered = reader.ReadMessages(
      [&](const McapMessage& message) {
        messages.push_back(TestMessage{message.channel->id, message.sequence, message.log_time_ns,
                                       message.publish_time_ns,
                                       Bytes(message.data.begin(), message.data.end())});
      },
      topic);
  EXPECT_EQ(delivered, messages.size());
  return messages;
}

// ---- Independent parsing of the written bytes (little-endian, bounds-checked by .at())

std::uint64_t LittleEndianAt(const Bytes& bytes, std::uint64_t offset, int size) {
  std::uint64_t value = 0;
  for (int i = 0; i < size; ++i) {
    value |= std::to_integer<std::uint64_t>(bytes.at(static_cast<std::size_t>(offset) + i))
             << (8 * i);
  }
  return value;
}
std::uint8_t U8At(const Bytes& b, std::uint64_t o) {
  return static_cast<std::uint8_t>(LittleEndianAt(b, o, 1));
}
std::uint16_t U16At(const Bytes& b, std::uint64_t o) {
  return static_cast<std::uint16_t>(LittleEndianAt(b, o, 2));
}
std::uint32_t U32At(const Bytes& b, std::uint64_t o) {
  return static_cast<std::uint32_t>(LittleEndianAt(b, o, 4));
}
std::uint64_t U64At(const Bytes& b, std::uint64_t o) {
  return LittleEndianAt(b, o, 8);
}
std::string StringAt(const Bytes& b, std::uint64_t o) {
  const std::uint32_t length = U32At(b, o);
  std::string text;
  for (std::uint32_t i = 0; i < length; ++i) {
    text.push_back(static_cast<char>(U8At(b, o + 4 + i)));
  }
  return text;
}

constexpr std::uint64_t kMagicSize = 8;
constexpr std::uint64_t kPrefix = 9;  // opcode + u64 length
constexpr std::uint64_t kFooterSize = kPrefix + 20;

bool HasMagicAt(const Bytes& bytes, std::uint64_t offset) {
  const char magic[] = "\x89MCAP0\r\n";
  for (std::uint64_t i = 0; i < kMagicSize; ++i) {
    if (U8At(bytes, offset + i) != static_cast<std::uint8_t>(magic[i])) {
      return false;
    }
  }
  return true;
}

struct Footer {
  std::uint64_t offset;
  std::uint64_t summary_start;
  std::uint64_t summary_offset_start;
  std::uint32_t summary_crc;
};

Footer ParseFooter(const Bytes& bytes) {
  const std::uint64_t offset = bytes.size() - kMagicSize - kFooterSize;
  EXPECT_EQ(U8At(bytes, offset), 0x02);
  EXPECT_EQ(U64At(bytes, offset + 1), 20u);
  return {offset, U64At(bytes, offset + 9), U64At(bytes, offset + 17), U32At(bytes, offset + 25)};
}

struct Record {
  std::uint8_t opcode;
  std::uint64_t offset;
  std::uint64_t length;  // content length
};

std::vector<Record> RecordsBetween(const Bytes& bytes, std::uint64_t begin, std::uint64_t end) {
  std::vector<Record> records;
  for (std::uint64_t at = begin; at < end;) {
    const Record record{U8At(bytes, at), at, U64At(bytes, at + 1)};
    records.push_back(record);
    at += kPrefix + record.length;
    EXPECT_LE(at, end);
  }
  return records;
}

struct ChunkIndex {
  std::uint64_t start_time, end_time, chunk_start, chunk_length;
  std::vector<std::pair<std::uint16_t, std::uint64_t>> message_index_offsets;
  std::uint64_t message_index_length;
  std::string compression;
  std::uint64_t compressed_size, uncompressed_size;
  std::uint64_t message_count;  // from the message index records it points at
};

std::vector<ChunkIndex> ParseChunkIndexes(const Bytes& bytes) {
  const Footer footer = ParseFooter(bytes);
  std::vector<ChunkIndex> indexes;
  for (const Record& record : RecordsBetween(bytes, footer.summary_start, footer.offset)) {
    if (record.opcode != 0x08) {
      continue;
    }
    std::uint64_t at = record.offset + kPrefix;
    ChunkIndex index;
    index.start_time = U64At(bytes, at);
    index.end_time = U64At(bytes, at + 8);
    index.chunk_start = U64At(bytes, at + 16);
    index.chunk_length = U64At(bytes, at + 24);
    const std::uint32_t map_length = U32At(bytes, at + 32);
    at += 36;
    for (std::uint64_t entry = at; entry < at + map_length; entry += 10) {
      index.message_index_offsets.emplace_back(U16At(bytes, entry), U64At(bytes, entry + 2));
    }
    at += map_length;
    index.message_index_length = U64At(bytes, at);
    index.compression = StringAt(bytes, at + 8);
    at += 8 + 4 + index.compression.size();
    index.compressed_size = U64At(bytes, at);
    index.uncompressed_size = U64At(bytes, at + 8);
    EXPECT_EQ(at + 16, record.offset + kPrefix + record.length);
    index.message_count = 0;
    for (const auto& [channel_id, offset] : index.message_index_offsets) {
      const std::uint64_t entries_length = U32At(bytes, offset + kPrefix + 2);
      index.message_count += entries_length / 16;
    }
    indexes.push_back(std::move(index));
  }
  return indexes;
}

// Offset of the `records` field of the chunk record at `chunk_start`.
std::uint64_t ChunkRecordsOffset(const Bytes& bytes, std::uint64_t chunk_start) {
  const std::uint64_t compression_at = chunk_start + kPrefix + 8 + 8 + 8 + 4;
  return compression_at + 4 + U32At(bytes, compression_at) + 8;
}

// Messages of the log in the chunks that `keep` accepts, in order.
template <typename Keep>
std::vector<TestMessage> MessagesOfChunks(const TestLog& log, const std::vector<ChunkIndex>& chunks,
                                          Keep keep) {
  std::vector<TestMessage> kept;
  std::size_t next = 0;
  for (std::size_t i = 0; i < chunks.size(); ++i) {
    for (std::uint64_t m = 0; m < chunks[i].message_count; ++m, ++next) {
      if (keep(i)) {
        kept.push_back(log.messages.at(next));
      }
    }
  }
  EXPECT_EQ(next, log.messages.size());
  return kept;
}

McapWriterOptions SmallChunks(McapCompression compression, std::uint64_t chunk_size = 2048) {
  McapWriterOptions options;
  options.compression = compression;
  options.chunk_size = chunk_size;
  return options;
}

bool AnyProblemMentions(const McapReadReport& report, const std::string& text) {
  return std::any_of(report.problems.begin(), report.problems.end(),
                     [&](const std::string& line) { return line.find(text) != std::string::npos; });
}

// ---- Round trips

TEST_F(McapRoundTrip, MessagesComeBackInOrderWithTimesAndBytes) {
  const fs::path path = Path("log.mcap");
  McapWriterOptions options;
  options.profile = "x-ace";
  const TestLog log = WriteTestLog(path, options, 2000, 1);

  io::McapReader reader(path);
  EXPECT_EQ(ReadAll(reader), log.messages);
  EXPECT_EQ(reader.profile(), "x-ace");
  EXPECT_EQ(reader.library().substr(0, 4), "ace ");
  EXPECT_TRUE(reader.report().summary_valid);
  EXPECT_FALSE(reader.report().truncated);
  EXPECT_EQ(reader.report().chunks_corrupt, 0u);
  EXPECT_TRUE(reader.report().data_end_found);
  EXPECT_FALSE(reader.report().data_section_crc_mismatch);
  EXPECT_TRUE(reader.report().problems.empty()) << reader.report().problems.front();
}

TEST_F(McapRoundTrip, SequenceNumbersCountPerChannelFromZero) {
  const fs::path path = Path("log.mcap");
  const TestLog log = WriteTestLog(path, {}, 500, 2);
  io::McapReader reader(path);
  std::map<std::uint16_t, std::uint32_t> next;
  for (const TestMessage& message : ReadAll(reader)) {
    EXPECT_EQ(message.sequence, next[message.channel_id]++);
  }
  EXPECT_EQ(next.size(), 3u);
}

TEST_F(McapRoundTrip, SchemasAndChannelsComeBackWithIdsFromOne) {
  const fs::path path = Path("log.mcap");
  WriteTestLog(path, {}, 10, 3);
  io::McapReader reader(path);
  ASSERT_EQ(reader.schemas().size(), 2u);
  const McapSchema& ball = reader.schemas().at(1);
  EXPECT_EQ(ball.name, "ace::msgs::BallState");
  EXPECT_EQ(ball.encoding, "omgidl");
  const std::string_view idl = "struct BallState { double x; };";
  EXPECT_EQ(ball.data, Bytes(AsBytes(idl).begin(), AsBytes(idl).end()));
  ASSERT_EQ(reader.channels().size(), 3u);
  const McapChannel& channel = reader.channels().at(1);
  EXPECT_EQ(channel.topic, "/ball/state");
  EXPECT_EQ(channel.schema_id, 1);
  EXPECT_EQ(channel.message_encoding, "cdr");
  EXPECT_EQ(channel.metadata, (std::map<std::string, std::string>{{"hz", "500"}}));
  EXPECT_EQ(reader.channels().at(3).schema_id, 0);
  EXPECT_EQ(reader.channels().at(3).message_encoding, "json");
}

TEST_F(McapRoundTrip, UncompressedFilesReadBackTheSame) {
  const fs::path path = Path("log.mcap");
  const TestLog log = WriteTestLog(path, SmallChunks(McapCompression::kNone, 8192), 1500, 4);
  io::McapReader reader(path);
  EXPECT_EQ(ReadAll(reader), log.messages);
  EXPECT_TRUE(reader.report().summary_valid);
  EXPECT_TRUE(reader.report().problems.empty());
  for (const ChunkIndex& chunk : ParseChunkIndexes(ReadBytes(path))) {
    EXPECT_EQ(chunk.compression, "");
    EXPECT_EQ(chunk.compressed_size, chunk.uncompressed_size);
  }
}

TEST_F(McapRoundTrip, ManyMessagesSpanSeveralChunks) {
  const fs::path path = Path("log.mcap");
  const TestLog log = WriteTestLog(path, SmallChunks(McapCompression::kZstd, 4096), 5000, 5);
  io::McapReader reader(path);
  EXPECT_EQ(ReadAll(reader), log.messages);
  const std::vector<ChunkIndex> chunks = ParseChunkIndexes(ReadBytes(path));
  // ~150 bytes per message on average, 4 KiB per chunk: well over a hundred chunks.
  EXPECT_GT(chunks.size(), 100u);
  EXPECT_EQ(reader.report().chunks_read, chunks.size());
  EXPECT_EQ(reader.Statistics().chunk_count, chunks.size());
  for (std::size_t i = 0; i < chunks.size(); ++i) {
    EXPECT_EQ(chunks[i].compression, "zstd");
    // A chunk closes at the first message that takes it to chunk_size, so it overshoots by less
    // than one message record (9 + 22 + 300 bytes at most); only the last one may be smaller.
    EXPECT_LT(chunks[i].uncompressed_size, 4096u + 9 + 22 + 300);
    if (i + 1 < chunks.size()) {
      EXPECT_GE(chunks[i].uncompressed_size, 4096u);
    }
  }
}

TEST_F(McapRoundTrip, MetadataComesBackWithNameAndValues) {
  const fs::path path = Path("log.mcap");
  {
    io::McapWriter writer(path);
    writer.AddMetadata("config", kConfig);
    writer.AddMetadata("empty", {});
    writer.Close();
  }
  io::McapReader reader(path);
  ASSERT_EQ(reader.metadata().size(), 2u);
  EXPECT_EQ(reader.metadata()[0].name, "config");
  EXPECT_EQ(reader.metadata()[0].values, kConfig);
  EXPECT_EQ(reader.metadata()[1].name, "empty");
  EXPECT_TRUE(reader.metadata()[1].values.empty());
  EXPECT_EQ(reader.Statistics().metadata_count, 2u);
}

TEST_F(McapRoundTrip, TopicFilterDeliversOnlyThatTopicInOrder) {
  const fs::path path = Path("log.mcap");
  const TestLog log = WriteTestLog(path, SmallChunks(McapCompression::kZstd), 1000, 6);
  std::vector<TestMessage> expected;
  std::copy_if(log.messages.begin(), log.messages.end(), std::back_inserter(expected),
               [&](const TestMessage& m) { return log.topics.at(m.channel_id) == "/arm/command"; });
  io::McapReader reader(path);
  EXPECT_EQ(ReadAll(reader, "/arm/command"), expected);
  EXPECT_TRUE(ReadAll(reader, "/no/such/topic").empty());
  EXPECT_EQ(ReadAll(reader).size(), log.messages.size());  // the reader can be read again
}

TEST_F(McapRoundTrip, EmptyLogIsAValidFile) {
  const fs::path path = Path("empty.mcap");
  io::McapWriter(path).Close();
  io::McapReader reader(path);
  EXPECT_TRUE(ReadAll(reader).empty());
  EXPECT_TRUE(reader.report().summary_valid);
  EXPECT_TRUE(reader.report().problems.empty());
  const McapStatistics statistics = reader.Statistics();
  EXPECT_TRUE(statistics.from_summary);
  EXPECT_EQ(statistics.message_count, 0u);
  EXPECT_EQ(statistics.chunk_count, 0u);
}

TEST_F(McapRoundTrip, DestructorCompletesAnUnclosedFile) {
  const fs::path path = Path("log.mcap");
  {
    io::McapWriter writer(path);
    const std::uint16_t channel = writer.AddChannel(0, "/t", "json");
    writer.Write(channel, 5, 4, AsBytes("{}"));
  }
  io::McapReader reader(path);
  EXPECT_EQ(ReadAll(reader).size(), 1u);
  EXPECT_TRUE(reader.report().summary_valid);
  EXPECT_FALSE(reader.report().truncated);
}

// ---- Statistics

TEST_F(McapRoundTrip, SummaryStatisticsMatchWhatWasWritten) {
  const fs::path path = Path("log.mcap");
  const TestLog log = WriteTestLog(path, SmallChunks(McapCompression::kZstd, 8192), 3000, 7);
  std::map<std::uint16_t, std::uint64_t> counts;
  for (const TestMessage& message : log.messages) {
    ++counts[message.channel_id];
  }
  io::McapReader reader(path);
  const McapStatistics statistics = reader.Statistics();
  EXPECT_TRUE(statistics.from_summary);
  EXPECT_EQ(statistics.message_count, log.messages.size());
  EXPECT_EQ(statistics.channel_message_counts, counts);
  EXPECT_EQ(statistics.message_start_time_ns, log.messages.front().log_time);
  EXPECT_EQ(statistics.message_end_time_ns, log.messages.back().log_time);
  EXPECT_EQ(statistics.schema_count, 2u);
  EXPECT_EQ(statistics.channel_count, 3u);
  EXPECT_EQ(statistics.metadata_count, 1u);
  EXPECT_EQ(statistics.attachment_count, 0u);
  EXPECT_EQ(statistics.chunk_count, ParseChunkIndexes(ReadBytes(path)).size());
}

TEST_F(McapRoundTrip, ScanStatisticsWithoutSummaryEqualSummaryStatistics) {
  const fs::path path = Path("log.mcap");
  WriteTestLog(path, SmallChunks(McapCompression::kZstd, 8192), 3000, 8);
  const McapStatistics from_summary = io::McapReader(path).Statistics();

  // Without its last byte the trailing magic is gone, and with it the footer and summary.
  Bytes bytes = ReadBytes(path);
  bytes.pop_back();
  const fs::path cut = Path("cut.mcap");
  WriteBytes(cut, bytes);
  io::McapReader reader(cut);
  EXPECT_FALSE(reader.report().summary_valid);
  const McapStatistics scanned = reader.Statistics();
  EXPECT_FALSE(scanned.from_summary);
  EXPECT_EQ(scanned.message_count, from_summary.message_count);
  EXPECT_EQ(scanned.channel_message_counts, from_summary.channel_message_counts);
  EXPECT_EQ(scanned.message_start_time_ns, from_summary.message_start_time_ns);
  EXPECT_EQ(scanned.message_end_time_ns, from_summary.message_end_time_ns);
  EXPECT_EQ(scanned.chunk_count, from_summary.chunk_count);
  EXPECT_EQ(scanned.schema_count, from_summary.schema_count);
  EXPECT_EQ(scanned.channel_count, from_summary.channel_count);
  EXPECT_EQ(scanned.metadata_count, from_summary.metadata_count);
}

// ---- Layout of the written bytes, parsed here without the reader

TEST_F(McapFile, StartsWithMagicAndHeaderAndEndsWithFooterAndMagic) {
  const fs::path path = Path("log.mcap");
  McapWriterOptions options;
  options.profile = "x-ace";
  WriteTestLog(path, options, 100, 9);
  const Bytes bytes = ReadBytes(path);
  ASSERT_TRUE(HasMagicAt(bytes, 0));
  ASSERT_TRUE(HasMagicAt(bytes, bytes.size() - kMagicSize));
  EXPECT_EQ(U8At(bytes, 8), 0x01);
  EXPECT_EQ(StringAt(bytes, 8 + kPrefix), "x-ace");
  EXPECT_EQ(StringAt(bytes, 8 + kPrefix + 4 + 5).substr(0, 4), "ace ");
  const Footer footer = ParseFooter(bytes);
  EXPECT_GT(footer.summary_start, 0u);
  EXPECT_GT(footer.summary_offset_start, footer.summary_start);
}

TEST_F(McapFile, DataEndAndSummaryCrcsCoverTheSpecifiedBytes) {
  const fs::path path = Path("log.mcap");
  WriteTestLog(path, SmallChunks(McapCompression::kZstd), 500, 10);
  const Bytes bytes = ReadBytes(path);
  const Footer footer = ParseFooter(bytes);
  // Data End (4 content bytes) ends where the summary starts; its CRC covers all before it.
  const std::uint64_t data_end = footer.summary_start - kPrefix - 4;
  ASSERT_EQ(U8At(bytes, data_end), 0x0F);
  EXPECT_EQ(U64At(bytes, data_end + 1), 4u);
  EXPECT_EQ(U32At(bytes, data_end + kPrefix),
            Crc32(std::span(bytes).first(static_cast<std::size_t>(data_end))));
  // The summary CRC runs from the summary start through the footer's summary_offset_start.
  const std::uint64_t crc_end = footer.offset + kPrefix + 16;
  EXPECT_EQ(footer.summary_crc, Crc32(std::span(bytes).subspan(
                                    static_cast<std::size_t>(footer.summary_start),
                                    static_cast<std::size_t>(crc_end - footer.summary_start))));
}

TEST_F(McapFile, SummaryIsGroupedByOpcodeAndSummaryOffsetsPointAtTheGroups) {
  const fs::path path = Path("log.mcap");
  WriteTestLog(path, SmallChunks(McapCompression::kZstd), 500, 11);
  const Bytes bytes = ReadBytes(path);
  const Footer footer = ParseFooter(bytes);
  const std::vector<Record> summary =
      RecordsBetween(bytes, footer.summary_start, footer.summary_offset_start);
  std::vector<std::uint8_t> group_order;
  for (const Record& record : summary) {
    if (group_order.empty() || group_order.back() != record.opcode) {
      group_order.push_back(record.opcode);
    }
  }
  // Schemas, Channels, Statistics, Chunk Indexes, Metadata Indexes; each group once.
  EXPECT_EQ(group_order, (std::vector<std::uint8_t>{0x03, 0x04, 0x0B, 0x08, 0x0D}));

  const std::vector<Record> offsets =
      RecordsBetween(bytes, footer.summary_offset_start, footer.offset);
  ASSERT_EQ(offsets.size(), group_order.size());
  for (std::size_t i = 0; i < offsets.size(); ++i) {
    ASSERT_EQ(offsets[i].opcode, 0x0E);
    const std::uint8_t group_opcode = U8At(bytes, offsets[i].offset + kPrefix);
    const std::uint64_t start = U64At(bytes, offsets[i].offset + kPrefix + 1);
    const std::uint64_t length = U64At(bytes, offsets[i].offset + kPrefix + 9);
    EXPECT_EQ(group_opcode, group_order[i]);
    for (const Record& record : RecordsBetween(bytes, start, start + length)) {
      EXPECT_EQ(record.opcode, group_opcode);
    }
  }
}

TEST_F(McapFile, ChunkIndexesPointAtChunkRecordsAndTheirMessageIndexes) {
  const fs::path path = Path("log.mcap");
  const TestLog log = WriteTestLog(path, SmallChunks(McapCompression::kZstd), 1000, 12);
  const Bytes bytes = ReadBytes(path);
  const Footer footer = ParseFooter(bytes);
  const std::vector<ChunkIndex> chunks = ParseChunkIndexes(bytes);
  ASSERT_GT(chunks.size(), 10u);

  // Chunk records found by a linear scan of the data section, to compare with the index.
  std::vector<std::uint64_t> scanned_chunks;
  for (const Record& record : RecordsBetween(bytes, kMagicSize, footer.summary_start)) {
    if (record.opcode == 0x06) {
      scanned_chunks.push_back(record.offset);
    }
  }
  ASSERT_EQ(scanned_chunks.size(), chunks.size());

  std::uint64_t total_messages = 0;
  for (std::size_t i = 0; i < chunks.size(); ++i) {
    const ChunkIndex& chunk = chunks[i];
    SCOPED_TRACE("chunk " + std::to_string(i));
    EXPECT_EQ(chunk.chunk_start, scanned_chunks[i]);
    ASSERT_EQ(U8At(bytes, chunk.chunk_start), 0x06);
    EXPECT_EQ(kPrefix + U64At(bytes, chunk.chunk_start + 1), chunk.chunk_length);
    const std::uint64_t fields = chunk.chunk_start + kPrefix;
    EXPECT_EQ(U64At(bytes, fields), chunk.start_time);
    EXPECT_EQ(U64At(bytes, fields + 8), chunk.end_time);
    EXPECT_EQ(U64At(bytes, fields + 16), chunk.uncompressed_size);
    EXPECT_NE(U32At(bytes, fields + 24), 0u);  // uncompressed_crc is always written
    EXPECT_EQ(StringAt(bytes, fields + 28), chunk.compression);
    const std::uint64_t records = ChunkRecordsOffset(bytes, chunk.chunk_start);
    EXPECT_EQ(U64At(bytes, records - 8), chunk.compressed_size);
    EXPECT_EQ(records + chunk.compressed_size, chunk.chunk_start + chunk.chunk_length);

    // Message indexes follow the chunk back to back, one per channel used in it.
    std::uint64_t expected_offset = chunk.chunk_start + chunk.chunk_length;
    std::set<std::uint16_t> channels;
    for (const auto& [channel_id, offset] : chunk.message_index_offsets) {
      EXPECT_EQ(offset, expected_offset);
      ASSERT_EQ(U8At(bytes, offset), 0x07);
      EXPECT_EQ(U16At(bytes, offset + kPrefix), channel_id);
      EXPECT_TRUE(channels.insert(channel_id).second);
      expected_offset += kPrefix + U64At(bytes, offset + 1);
    }
    EXPECT_EQ(expected_offset - (chunk.chunk_start + chunk.chunk_length),
              chunk.message_index_length);
    total_messages += chunk.message_count;
  }
  EXPECT_EQ(total_messages, log.messages.size());
}

TEST_F(McapFile, MessageIndexEntriesPointAtMessagesInsideTheChunk) {
  // Uncompressed, so the chunk records can be followed in the file bytes directly.
  const fs::path path = Path("log.mcap");
  const TestLog log = WriteTestLog(path, SmallChunks(McapCompression::kNone), 400, 13);
  const Bytes bytes = ReadBytes(path);
  std::size_t checked = 0;
  for (const ChunkIndex& chunk : ParseChunkIndexes(bytes)) {
    const std::uint64_t records = ChunkRecordsOffset(bytes, chunk.chunk_start);
    for (const auto& [channel_id, index_offset] : chunk.message_index_offsets) {
      const std::uint64_t entries_at = index_offset + kPrefix + 2 + 4;
      const std::uint32_t entries_length = U32At(bytes, entries_at - 4);
      std::uint64_t previous_time = 0;
      for (std::uint64_t e = entries_at; e < entries_at + entries_length; e += 16) {
        const std::uint64_t log_time = U64At(bytes, e);
        const std::uint64_t message = records + U64At(bytes, e + 8);
        ASSERT_EQ(U8At(bytes, message), 0x05);
        EXPECT_EQ(U16At(bytes, message + kPrefix), channel_id);
        EXPECT_EQ(U64At(bytes, message + kPrefix + 6), log_time);
        EXPECT_GE(log_time, previous_time);
        EXPECT_GE(log_time, chunk.start_time);
        EXPECT_LE(log_time, chunk.end_time);
        previous_time = log_time;
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, log.messages.size());
}

// ---- Damaged files

TEST_F(McapReader, TruncatedFileRecoversUpToLastCompleteChunk) {
  const fs::path path = Path("log.mcap");
  const TestLog log = WriteTestLog(path, SmallChunks(McapCompression::kZstd), 300, 14, 100);
  const Bytes bytes = ReadBytes(path);
  const std::vector<ChunkIndex> chunks = ParseChunkIndexes(bytes);
  ASSERT_GT(chunks.size(), 5u);

  // Every 23rd offset, plus every offset near a chunk boundary and near the end.
  std::set<std::size_t> cuts;
  for (std::size_t cut = 0; cut <= bytes.size(); cut += 23) {
    cuts.insert(cut);
  }
  for (const ChunkIndex& chunk : chunks) {
    for (std::uint64_t boundary : {chunk.chunk_start, chunk.chunk_start + chunk.chunk_length}) {
      for (std::uint64_t d = 0; d < 20; ++d) {
        cuts.insert(static_cast<std::size_t>(boundary + d - 10));
      }
    }
  }
  for (std::size_t d = 0; d <= 80; ++d) {
    cuts.insert(bytes.size() - d);
  }

  const fs::path cut_path = Path("cut.mcap");
  std::size_t previous_count = 0;
  for (const std::size_t cut : cuts) {
    SCOPED_TRACE("cut at " + std::to_string(cut) + " of " + std::to_string(bytes.size()));
    WriteBytes(cut_path, std::span(bytes).first(cut));
    if (cut < kMagicSize) {
      EXPECT_THROW(io::McapReader{cut_path}, std::runtime_error);
      continue;
    }
    std::vector<TestMessage> read;
    ASSERT_NO_THROW({
      io::McapReader reader(cut_path);
      read = ReadAll(reader);
      EXPECT_EQ(reader.report().truncated, cut < bytes.size());
      EXPECT_EQ(reader.report().summary_valid, cut == bytes.size());
      EXPECT_EQ(reader.report().chunks_corrupt, 0u);
      EXPECT_EQ(reader.Statistics().message_count, read.size());
      if (cut < bytes.size()) {
        EXPECT_FALSE(reader.report().problems.empty());
      }
      if (cut >= chunks.front().chunk_start) {
        EXPECT_EQ(reader.channels().size(), 3u);
        EXPECT_EQ(reader.metadata().size(), 1u);
      }
    });
    // Exactly the messages of the chunks that are complete before the cut.
    const std::vector<TestMessage> expected = MessagesOfChunks(log, chunks, [&](std::size_t i) {
      return chunks[i].chunk_start + chunks[i].chunk_length <= cut;
    });
    ASSERT_EQ(read, expected);
    EXPECT_GE(read.size(), previous_count);
    previous_count = read.size();
  }
  EXPECT_EQ(previous_count, log.messages.size());
}

void FlipBytes(Bytes& bytes, std::uint64_t begin, std::uint64_t count) {
  for (std::uint64_t i = 0; i < count; ++i) {
    bytes.at(static_cast<std::size_t>(begin + i)) ^= std::byte{0xFF};
  }
}

TEST_F(McapReader, CorruptedChunkIsSkippedAndCounted) {
  for (const McapCompression compression : {McapCompression::kZstd, McapCompression::kNone}) {
    SCOPED_TRACE(compression == McapCompression::kZstd ? "zstd" : "uncompressed");
    const fs::path path = Path("log.mcap");
    const TestLog log = WriteTestLog(path, SmallChunks(compression), 500, 15);
    Bytes bytes = ReadBytes(path);
    const std::vector<ChunkIndex> chunks = ParseChunkIndexes(bytes);
    ASSERT_GT(chunks.size(), 4u);
    const ChunkIndex& victim = chunks[2];
    FlipBytes(bytes, ChunkRecordsOffset(bytes, victim.chunk_start) + victim.compressed_size / 2, 4);
    const fs::path damaged = Path("damaged.mcap");
    WriteBytes(damaged, bytes);

    io::McapReader reader(damaged);
    EXPECT_EQ(ReadAll(reader), MessagesOfChunks(log, chunks, [](std::size_t i) { return i != 2; }));
    EXPECT_EQ(reader.report().chunks_corrupt, 1u);
    EXPECT_EQ(reader.report().chunks_read, chunks.size() - 1);
    EXPECT_TRUE(
        AnyProblemMentions(reader.report(), "offset " + std::to_string(victim.chunk_start) + ":"));
    EXPECT_FALSE(reader.report().truncated);
    EXPECT_TRUE(reader.report().data_section_crc_mismatch);
    // The summary itself is intact, so its statistics still count every written message.
    EXPECT_TRUE(reader.report().summary_valid);
    EXPECT_EQ(reader.Statistics().message_count, log.messages.size());
  }
}

TEST_F(McapReader, ChunkWhoseInnerRecordRunsPastItsEndIsSkipped) {
  const fs::path path = Path("log.mcap");
  const TestLog log = WriteTestLog(path, SmallChunks(McapCompression::kNone), 300, 16);
  Bytes bytes = ReadBytes(path);
  const std::vector<ChunkIndex> chunks = ParseChunkIndexes(bytes);
  // Zero the CRC (= not checked) so that the structural check is what catches the damage,
  // then make the first inner record claim more bytes than the chunk holds.
  const std::uint64_t crc_at = chunks[1].chunk_start + kPrefix + 24;
  for (int i = 0; i < 4; ++i) {
    bytes.at(static_cast<std::size_t>(crc_at + i)) = std::byte{0};
  }
  const std::uint64_t first_record = ChunkRecordsOffset(bytes, chunks[1].chunk_start);
  bytes.at(static_cast<std::size_t>(first_record + 1 + 6)) = std::byte{0x7F};
  const fs::path damaged = Path("damaged.mcap");
  WriteBytes(damaged, bytes);

  io::McapReader reader(damaged);
  EXPECT_EQ(ReadAll(reader), MessagesOfChunks(log, chunks, [](std::size_t i) { return i != 1; }));
  EXPECT_EQ(reader.report().chunks_corrupt, 1u);
  EXPECT_TRUE(AnyProblemMentions(reader.report(), "runs past the end of the chunk"));
}

TEST_F(McapReader, CorruptChunkLengthResumesAtNextIndexedChunk) {
  const fs::path path = Path("log.mcap");
  const TestLog log = WriteTestLog(path, SmallChunks(McapCompression::kZstd), 500, 17);
  Bytes bytes = ReadBytes(path);
  const std::vector<ChunkIndex> chunks = ParseChunkIndexes(bytes);
  bytes.at(static_cast<std::size_t>(chunks[3].chunk_start + 1 + 6)) = std::byte{0x7F};
  const fs::path damaged = Path("damaged.mcap");
  WriteBytes(damaged, bytes);

  io::McapReader reader(damaged);
  EXPECT_EQ(ReadAll(reader), MessagesOfChunks(log, chunks, [](std::size_t i) { return i != 3; }));
  EXPECT_EQ(reader.report().chunks_corrupt, 1u);
  EXPECT_FALSE(reader.report().truncated);
  EXPECT_TRUE(AnyProblemMentions(reader.report(), std::to_string(chunks[4].chunk_start)));
}

TEST_F(McapReader, RandomlyDamagedFilesNeverThrowOrReadOutOfBounds) {
  // Run under AddressSanitizer this also checks that no input makes the reader read past a
  // buffer. Damage: a few random bytes, a random byte run, or a random u64 (lengths) anywhere
  // after the leading magic, sometimes with a random cut.
  for (const McapCompression compression : {McapCompression::kZstd, McapCompression::kNone}) {
    const fs::path path = Path("log.mcap");
    WriteTestLog(path, SmallChunks(compression, 1024), 120, 18, 64);
    const Bytes original = ReadBytes(path);
    const fs::path damaged = Path("damaged.mcap");
    std::mt19937 random(19);
    std::uniform_int_distribution<std::size_t> position(kMagicSize, original.size() - 1);
    std::uniform_int_distribution<int> byte(0, 255);
    for (int trial = 0; trial < 300; ++trial) {
      Bytes bytes = original;
      const int kind = trial % 4;
      if (kind == 0) {
        for (int i = 0; i < 1 + trial % 7; ++i) {
          bytes[position(random)] = static_cast<std::byte>(byte(random));
        }
      } else if (kind == 1) {
        const std::size_t at = position(random);
        for (std::size_t i = at; i < std::min(bytes.size(), at + 40); ++i) {
          bytes[i] = static_cast<std::byte>(byte(random));
        }
      } else {
        const std::size_t at = std::min(position(random), bytes.size() - 8);
        for (std::size_t i = 0; i < 8; ++i) {
          bytes[at + i] = static_cast<std::byte>(i < 4 ? byte(random) : (kind == 2 ? 0 : 0xFF));
        }
      }
      if (trial % 5 == 0) {
        bytes.resize(position(random));
      }
      WriteBytes(damaged, bytes);
      ASSERT_NO_THROW({
        io::McapReader reader(damaged);
        ReadAll(reader);
        reader.Statistics();
      }) << "trial "
         << trial;
    }
  }
}

TEST_F(McapReader, MagicFollowedByGarbageIsReportedNotThrown) {
  Bytes bytes = {std::byte{0x89}, std::byte{'M'}, std::byte{'C'},  std::byte{'A'},
                 std::byte{'P'},  std::byte{'0'}, std::byte{'\r'}, std::byte{'\n'}};
  std::mt19937 random(20);
  for (int i = 0; i < 5000; ++i) {
    bytes.push_back(static_cast<std::byte>(random() & 0xFF));
  }
  const fs::path path = Path("garbage.mcap");
  WriteBytes(path, bytes);
  io::McapReader reader(path);
  ReadAll(reader);
  EXPECT_FALSE(reader.report().problems.empty());
  EXPECT_FALSE(reader.report().summary_valid);
}

TEST_F(McapReader, RejectsNonMcapFileWithFileName) {
  const fs::path text = Path("notes_not_mcap.txt");
  WriteBytes(text, AsBytes("PK\x03\x04 this is a zip, or a text file, but not MCAP"));
  const fs::path empty = Path("empty_file.mcap");
  WriteBytes(empty, {});
  const fs::path missing = Path("missing_file.mcap");
  for (const fs::path& path : {text, empty, missing}) {
    try {
      io::McapReader reader(path);
      ADD_FAILURE() << "no exception for " << path;
    } catch (const std::runtime_error& error) {
      EXPECT_NE(std::string(error.what()).find(path.filename().string()), std::string::npos)
          << error.what();
    }
  }
}

// ---- Writer contract

TEST_F(McapWriter, ThrowsNamingThePathWhenTheFileCannotBeCreated) {
  const fs::path path = Path("no_such_directory") / "log.mcap";
  try {
    io::McapWriter writer(path);
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find(path.string()), std::string::npos) << error.what();
  }
}

TEST_F(McapWriter, RejectsUnknownIdsAndUseAfterClose) {
  io::McapWriter writer(Path("log.mcap"));
  EXPECT_THROW(writer.AddChannel(1, "/t", "cdr"), std::invalid_argument);  // no schema 1 yet
  const std::uint16_t channel = writer.AddChannel(0, "/t", "json");
  EXPECT_EQ(channel, 1);
  EXPECT_THROW(writer.Write(0, 1, 1, {}), std::invalid_argument);
  EXPECT_THROW(writer.Write(2, 1, 1, {}), std::invalid_argument);
  writer.Close();
  writer.Close();  // a second Close does nothing
  EXPECT_THROW(writer.Write(channel, 1, 1, {}), std::logic_error);
  EXPECT_THROW(writer.AddMetadata("m", {}), std::logic_error);
}

TEST_F(McapWriter, RejectsZstdLevelOutOfRange) {
  McapWriterOptions options;
  options.zstd_level = 1000;
  EXPECT_THROW((io::McapWriter{Path("log.mcap"), options}), std::invalid_argument);
}

TEST_F(McapWriter, WriteDoesNotAllocateOnceBuffersHaveGrown) {
  for (const McapCompression compression : {McapCompression::kZstd, McapCompression::kNone}) {
    io::McapWriter writer(Path("log.mcap"), SmallChunks(compression, 16 * 1024));
    const std::uint16_t a = writer.AddChannel(0, "/a", "x-raw");
    const std::uint16_t b = writer.AddChannel(0, "/b", "x-raw");
    Bytes payload(200);
    for (std::size_t i = 0; i < payload.size(); ++i) {
      payload[i] = static_cast<std::byte>(i % 7);
    }
    std::uint64_t time = 0;
    // A few chunks of warm-up bring every buffer to its working size.
    for (int i = 0; i < 1000; ++i) {
      ++time;
      writer.Write(i % 3 == 0 ? b : a, time, time, payload);
    }
    const std::uint64_t before = ace::test::AllocationCount();
    // ~5000 * 231 bytes / 16 KiB: about 70 chunks closed while counting.
    for (int i = 0; i < 5000; ++i) {
      ++time;
      writer.Write(i % 3 == 0 ? b : a, time, time, payload);
    }
    const std::uint64_t allocations = ace::test::AllocationCount() - before;
    EXPECT_EQ(allocations, 0u);
    writer.Close();
  }
}

}  // namespace
