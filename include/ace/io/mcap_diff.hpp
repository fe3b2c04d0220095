// The first difference between two MCAP logs, message by message in file order: what
// `ace-tool replay diff` reports to show that a replay reproduced a run bit for bit, or where it
// did not. Two logs are alike when they have the same channels (topic, schema, encoding) and the
// same messages in the same order with the same log time, publish time and bytes; topics can be
// left out of the comparison (wall-time channels). Metadata that differs (the configuration) and
// damage found in either file are noted but are not differences themselves.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace ace::io {

struct McapDiffMessage {
  std::string topic;
  std::string schema;          // the channel's schema name ("" without one)
  std::uint64_t index = 0;     // among the compared messages of the file
  std::uint64_t in_topic = 0;  // among its topic's
  std::uint64_t log_time_ns = 0;
  std::uint64_t publish_time_ns = 0;
  std::vector<std::byte> data;
};

struct McapDifference {
  bool identical = true;
  std::uint64_t compared = 0;  // message pairs found alike before the first difference (all)
  std::string what;            // the first difference, one line; "" when identical
  // The messages at the first difference; one is absent where that log ended first.
  std::optional<McapDiffMessage> a, b;
  std::vector<std::string> notes;
};

// Compares `a` and `b`, leaving out the messages on `ignore_topics`. Throws std::runtime_error
// naming a file that cannot be read as MCAP.
McapDifference DiffMcap(const std::filesystem::path& a, const std::filesystem::path& b,
                        const std::set<std::string>& ignore_topics = {});

}  // namespace ace::io
