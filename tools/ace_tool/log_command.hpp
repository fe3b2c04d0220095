// `ace-tool log info FILE` and `ace-tool log cat FILE [--topic T]`: what an MCAP log holds;
// `ace-tool replay diff A B [--ignore T]...`: where two logs first differ.
#pragma once

#include <filesystem>
#include <iosfwd>
#include <set>
#include <string>

namespace ace::tool {

// Prints topics, schemas, counts, time range and any recovery problems. Returns the exit status:
// 0, or 1 when the file needed recovery (truncated, corrupt or unsupported chunks, a data CRC
// mismatch).
int RunLogInfo(const std::filesystem::path& file, std::ostream& out);

// Prints one JSON object per message, in file order.
int RunLogCat(const std::filesystem::path& file, const std::string& topic, std::ostream& out);

// Prints one JSON object: identical, the message pairs compared, the first difference (one line)
// with both messages (decoded where the schema is ours), and notes (metadata that differs,
// damage). Exit status 0 when the logs are alike, 1 when they differ.
int RunReplayDiff(const std::filesystem::path& a, const std::filesystem::path& b,
                  const std::set<std::string>& ignore, std::ostream& out);

}  // namespace ace::tool
