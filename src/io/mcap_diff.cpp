#include "ace/io/mcap_diff.hpp"

#include <algorithm>
#include <cstdio>
#include <map>

#include "ace/io/mcap_reader.hpp"

namespace ace::io {
namespace {

std::string ChannelText(const McapReader& reader, const McapChannel& c) {
  const auto schema = reader.schemas().find(c.schema_id);
  return c.topic + " (" + (schema != reader.schemas().end() ? schema->second.name : "no schema") +
         ", " + c.message_encoding + ")";
}

std::string SchemaName(const McapReader& reader, const McapChannel& c) {
  const auto schema = reader.schemas().find(c.schema_id);
  return schema != reader.schemas().end() ? schema->second.name : "";
}

std::string Seconds(std::uint64_t ns) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.9f s", static_cast<double>(ns) * 1e-9);
  return text;
}

void NoteProblems(const McapReader& reader, const std::string& label,
                  std::vector<std::string>& notes) {
  const McapReadReport& r = reader.report();
  if (r.truncated) notes.push_back(label + " is cut short (read up to its last complete record)");
  if (r.chunks_corrupt > 0) {
    notes.push_back(label + " has " + std::to_string(r.chunks_corrupt) +
                    " corrupt chunk(s), whose messages are not compared");
  }
}

}  // namespace

McapDifference DiffMcap(const std::filesystem::path& a_path, const std::filesystem::path& b_path,
                        const std::set<std::string>& ignore_topics) {
  McapReader a(a_path);
  McapReader b(b_path);
  McapDifference diff;
  NoteProblems(a, "A (" + a_path.string() + ")", diff.notes);
  NoteProblems(b, "B (" + b_path.string() + ")", diff.notes);

  // Metadata: noted, not a difference (another configuration may well give the same output).
  std::map<std::string, std::map<std::string, std::string>> meta_a, meta_b;
  for (const McapMetadata& m : a.metadata())
    meta_a[m.name] = m.values;
  for (const McapMetadata& m : b.metadata())
    meta_b[m.name] = m.values;
  for (const auto& [name, values] : meta_a) {
    const auto other = meta_b.find(name);
    if (other == meta_b.end()) {
      diff.notes.push_back("metadata '" + name + "' only in A");
    } else if (other->second != values) {
      diff.notes.push_back("metadata '" + name + "' differs");
    }
  }
  for (const auto& [name, values] : meta_b) {
    if (!meta_a.count(name)) diff.notes.push_back("metadata '" + name + "' only in B");
  }

  // Channels: every (topic, schema, encoding) of one log must be in the other (a topic may have
  // several channels).
  std::set<std::string> channels_a, channels_b;
  for (const auto& [id, c] : a.channels())
    if (!ignore_topics.count(c.topic)) channels_a.insert(ChannelText(a, c));
  for (const auto& [id, c] : b.channels())
    if (!ignore_topics.count(c.topic)) channels_b.insert(ChannelText(b, c));
  for (const std::string& text : channels_a) {
    if (!channels_b.count(text)) {
      diff.identical = false;
      diff.what = "channel " + text + " only in A";
      return diff;
    }
  }
  for (const std::string& text : channels_b) {
    if (!channels_a.count(text)) {
      diff.identical = false;
      diff.what = "channel " + text + " only in B";
      return diff;
    }
  }

  // Messages: A's in memory, B's compared as they are read.
  std::vector<McapDiffMessage> messages_a;
  std::map<std::string, std::uint64_t> per_topic;
  a.ReadMessages([&](const McapMessage& m) {
    if (ignore_topics.count(m.channel->topic)) return;
    McapDiffMessage copy;
    copy.topic = m.channel->topic;
    copy.schema = SchemaName(a, *m.channel);
    copy.index = messages_a.size();
    copy.in_topic = per_topic[copy.topic]++;
    copy.log_time_ns = m.log_time_ns;
    copy.publish_time_ns = m.publish_time_ns;
    copy.data.assign(m.data.begin(), m.data.end());
    messages_a.push_back(std::move(copy));
  });
  per_topic.clear();
  std::uint64_t index = 0;
  b.ReadMessages([&](const McapMessage& m) {
    if (!diff.identical || ignore_topics.count(m.channel->topic)) return;
    McapDiffMessage here;
    here.topic = m.channel->topic;
    here.index = index;
    here.in_topic = per_topic[here.topic]++;
    here.log_time_ns = m.log_time_ns;
    here.publish_time_ns = m.publish_time_ns;
    const auto label = [](const McapDiffMessage& x) {
      return x.topic + " #" + std::to_string(x.in_topic) + " at " + Seconds(x.log_time_ns);
    };
    if (index >= messages_a.size()) {
      here.schema = SchemaName(b, *m.channel);
      here.data.assign(m.data.begin(), m.data.end());
      diff.identical = false;
      diff.what =
          "message " + std::to_string(index) + ": A has ended; B goes on with " + label(here);
      diff.b = std::move(here);
      return;
    }
    const McapDiffMessage& there = messages_a[index];
    std::string what;
    if (there.topic != here.topic || there.in_topic != here.in_topic) {
      what = "A has " + label(there) + ", B has " + label(here);
    } else if (there.log_time_ns != here.log_time_ns) {
      what = label(there) + ": log time " + Seconds(there.log_time_ns) + " in A, " +
             Seconds(here.log_time_ns) + " in B";
    } else if (there.publish_time_ns != here.publish_time_ns) {
      what = label(there) + ": publish time " + Seconds(there.publish_time_ns) + " in A, " +
             Seconds(here.publish_time_ns) + " in B";
    } else if (!std::equal(there.data.begin(), there.data.end(), m.data.begin(), m.data.end())) {
      const auto first =
          std::mismatch(there.data.begin(), there.data.end(), m.data.begin(), m.data.end());
      what = label(there) + ": " + std::to_string(there.data.size()) + " bytes in A, " +
             std::to_string(m.data.size()) + " in B, first different byte at offset " +
             std::to_string(first.first - there.data.begin());
    }
    if (what.empty()) {
      ++index;
      ++diff.compared;
      return;
    }
    here.schema = SchemaName(b, *m.channel);
    here.data.assign(m.data.begin(), m.data.end());
    diff.identical = false;
    diff.what = "message " + std::to_string(index) + ": " + what;
    diff.a = there;
    diff.b = std::move(here);
  });
  if (diff.identical && index < messages_a.size()) {
    const McapDiffMessage& there = messages_a[index];
    diff.identical = false;
    diff.what = "message " + std::to_string(index) + ": B has ended; A goes on with " +
                there.topic + " #" + std::to_string(there.in_topic) + " at " +
                Seconds(there.log_time_ns);
    diff.a = there;
  }
  return diff;
}

}  // namespace ace::io
