// Reading MCAP logs for people: a summary like `mcap info`, messages as JSON lines, and where
// two logs first differ.
#include "log_command.hpp"

#include <cstdio>
#include <iomanip>
#include <iostream>
#include <map>

#include "ace/io/mcap_diff.hpp"
#include "ace/io/mcap_reader.hpp"
#include "message_json.hpp"

namespace ace::tool {
namespace {

std::string Seconds(std::uint64_t ns) {
  char text[64];
  std::snprintf(text, sizeof text, "%.9f s", static_cast<double>(ns) * 1e-9);
  return text;
}

std::string Hex(std::span<const std::byte> data) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string hex;
  hex.reserve(2 * data.size());
  for (const std::byte b : data) {
    hex += kDigits[std::to_integer<unsigned>(b) >> 4];
    hex += kDigits[std::to_integer<unsigned>(b) & 0xf];
  }
  return hex;
}

// The message decoded as "message" where `schema` is one of ours (and the bytes decode), else
// its bytes as "data_hex".
void PutPayload(nlohmann::json& j, std::string_view schema, std::span<const std::byte> data) {
  const std::optional<nlohmann::json> decoded =
      schema.empty() ? std::nullopt : DecodeMessageJson(schema, data);
  if (decoded) {
    j["message"] = *decoded;
  } else {
    j["data_hex"] = Hex(data);
  }
}

void PrintProblems(const io::McapReadReport& report, std::ostream& out) {
  if (report.problems.empty()) return;
  out << "problems:\n";
  for (const std::string& problem : report.problems)
    out << "  " << problem << '\n';
}

// Whether some of the file could not be read as written.
bool NeededRecovery(const io::McapReadReport& report) {
  return report.truncated || report.chunks_corrupt > 0 || report.chunks_unsupported > 0 ||
         report.data_section_crc_mismatch;
}

}  // namespace

int RunLogInfo(const std::filesystem::path& file, std::ostream& out) {
  io::McapReader reader(file);
  const io::McapStatistics stats = reader.Statistics();
  const io::McapReadReport& report = reader.report();
  const std::uint64_t duration = stats.message_end_time_ns - stats.message_start_time_ns;
  out << "file:      " << file.string() << '\n'
      << "library:   " << reader.library() << '\n'
      << "profile:   " << (reader.profile().empty() ? "(none)" : std::string(reader.profile()))
      << '\n'
      << "messages:  " << stats.message_count << '\n'
      << "chunks:    " << stats.chunk_count << '\n'
      << "start:     " << Seconds(stats.message_start_time_ns) << '\n'
      << "end:       " << Seconds(stats.message_end_time_ns) << '\n'
      << "duration:  " << Seconds(duration) << '\n'
      << "summary:   "
      << (report.summary_valid ? "valid" : "missing or invalid: statistics from a full scan")
      << '\n'
      << "channels:\n";
  for (const auto& [id, channel] : reader.channels()) {
    const auto count_it = stats.channel_message_counts.find(id);
    const std::uint64_t count =
        count_it == stats.channel_message_counts.end() ? 0 : count_it->second;
    const auto schema_it = reader.schemas().find(channel.schema_id);
    const std::string schema =
        schema_it == reader.schemas().end()
            ? "(no schema)"
            : schema_it->second.name + " [" + schema_it->second.encoding + "]";
    out << "  (" << id << ") " << std::left << std::setw(18) << channel.topic << std::right
        << std::setw(9) << count << " msgs";
    if (duration > 0 && count > 1) {
      out << " (" << std::fixed << std::setprecision(1)
          << static_cast<double>(count - 1) / (static_cast<double>(duration) * 1e-9) << " Hz)";
      out.unsetf(std::ios::floatfield);
    }
    out << "  " << schema << "  " << channel.message_encoding << '\n';
  }
  out << "schemas:   " << reader.schemas().size() << '\n'
      << "metadata:  " << reader.metadata().size();
  for (const io::McapMetadata& m : reader.metadata())
    out << " " << m.name;
  out << '\n';
  PrintProblems(report, out);
  return NeededRecovery(report) ? 1 : 0;
}

namespace {

nlohmann::json MessageJson(const io::McapDiffMessage& m) {
  nlohmann::json j = {{"topic", m.topic},
                      {"index", m.index},
                      {"in_topic", m.in_topic},
                      {"log_time", m.log_time_ns},
                      {"publish_time", m.publish_time_ns}};
  PutPayload(j, m.schema, m.data);
  return j;
}

}  // namespace

int RunReplayDiff(const std::filesystem::path& a, const std::filesystem::path& b,
                  const std::set<std::string>& ignore, std::ostream& out) {
  const io::McapDifference diff = io::DiffMcap(a, b, ignore);
  // In reading order: the verdict and the first difference before the messages.
  nlohmann::ordered_json j;
  j["identical"] = diff.identical;
  j["compared"] = diff.compared;
  if (!diff.identical) j["first_difference"] = diff.what;
  j["notes"] = diff.notes;
  if (diff.a) j["a"] = MessageJson(*diff.a);
  if (diff.b) j["b"] = MessageJson(*diff.b);
  out << j.dump(2) << '\n';
  return diff.identical ? 0 : 1;
}

int RunLogCat(const std::filesystem::path& file, const std::string& topic, std::ostream& out) {
  io::McapReader reader(file);
  reader.ReadMessages(
      [&](const io::McapMessage& message) {
        nlohmann::json line = {{"topic", message.channel->topic},
                               {"sequence", message.sequence},
                               {"log_time", message.log_time_ns},
                               {"publish_time", message.publish_time_ns}};
        const auto schema_it = reader.schemas().find(message.channel->schema_id);
        const bool ours =
            schema_it != reader.schemas().end() && message.channel->message_encoding == "cdr";
        PutPayload(line, ours ? schema_it->second.name : "", message.data);
        out << line.dump() << '\n';
      },
      topic);
  if (!reader.report().problems.empty()) PrintProblems(reader.report(), std::cerr);
  return NeededRecovery(reader.report()) ? 1 : 0;
}

}  // namespace ace::tool
