// McapReader: a linear, bounds-checked scan of the data section (chunks decompressed and checked
// against their CRC), plus a check of the footer and summary, which is used for statistics and to
// resume after a record whose length field is corrupt. Damage is reported, never thrown; what is
// recovered from which damage is listed in docs/logs.md.
#include "ace/io/mcap_reader.hpp"

#include <zstd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <limits>
#include <optional>
#include <set>
#include <stdexcept>
#include <utility>

#include "ace/core/crc32.hpp"
#include "mcap_records.hpp"

namespace ace::io {
namespace {

using core::Crc32;

using mcap::ByteReader;
using mcap::kRecordPrefixSize;
using mcap::Opcode;
using mcap::OpcodeName;

// Largest uncompressed chunk accepted: bounds what a corrupt size field can make us allocate.
// Writers use chunks of a few MiB.
constexpr std::uint64_t kMaxChunkUncompressedBytes = std::uint64_t{1} << 30;

struct DecompressionContextDeleter {
  void operator()(ZSTD_DCtx* context) const { ZSTD_freeDCtx(context); }
};

// The constructor's pass collects tables, statistics and problems; ReadMessages' pass delivers
// messages, taking the same path through the file without reporting again.
enum class Pass { kIndex, kDeliver };

enum class Decoded { kOk, kCorrupt, kUnsupported };

struct ChannelTally {
  std::uint64_t count = 0;
  std::uint64_t start_time = 0;
  std::uint64_t end_time = 0;
};

struct MessageFields {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;
  std::uint64_t publish_time = 0;
  std::span<const std::byte> data;
};

struct Delivery {
  const std::function<void(const McapMessage&)>* on_message = nullptr;
  std::string_view topic;
  std::uint64_t delivered = 0;
};

struct SummaryContents {
  std::vector<McapSchema> schemas;
  std::vector<McapChannel> channels;
  std::optional<McapStatistics> statistics;
  std::vector<std::uint64_t> chunk_starts;
};

std::string Hex32(std::uint32_t value) {
  char text[16];
  std::snprintf(text, sizeof(text), "0x%08x", value);
  return text;
}

std::string At(std::uint64_t offset) {
  return "offset " + std::to_string(offset) + ": ";
}

bool ParseSchema(std::span<const std::byte> content, McapSchema& schema) {
  ByteReader reader(content);
  schema.id = reader.U16();
  schema.name = reader.String();
  schema.encoding = reader.String();
  const auto data = reader.Bytes(reader.U32());
  schema.data.assign(data.begin(), data.end());
  return reader.ok();
}

bool ParseChannel(std::span<const std::byte> content, McapChannel& channel) {
  ByteReader reader(content);
  channel.id = reader.U16();
  channel.schema_id = reader.U16();
  channel.topic = reader.String();
  channel.message_encoding = reader.String();
  return mcap::ReadStringMap(reader, channel.metadata);
}

bool ParseMessage(std::span<const std::byte> content, MessageFields& message) {
  ByteReader reader(content);
  message.channel_id = reader.U16();
  message.sequence = reader.U32();
  message.log_time = reader.U64();
  message.publish_time = reader.U64();
  message.data = reader.Rest();
  return reader.ok();
}

bool ParseStatistics(std::span<const std::byte> content, McapStatistics& statistics) {
  ByteReader reader(content);
  statistics.message_count = reader.U64();
  statistics.schema_count = reader.U16();
  statistics.channel_count = reader.U32();
  statistics.attachment_count = reader.U32();
  statistics.metadata_count = reader.U32();
  statistics.chunk_count = reader.U32();
  statistics.message_start_time_ns = reader.U64();
  statistics.message_end_time_ns = reader.U64();
  ByteReader counts = reader.Prefixed32();
  while (counts.ok() && counts.remaining() > 0) {
    const std::uint16_t channel_id = counts.U16();
    const std::uint64_t count = counts.U64();
    if (counts.ok()) {
      statistics.channel_message_counts[channel_id] = count;
    }
  }
  statistics.from_summary = true;
  return counts.ok() && reader.ok();
}

bool SameSchema(const McapSchema& a, const McapSchema& b) {
  return a.name == b.name && a.encoding == b.encoding && a.data == b.data;
}

bool SameChannel(const McapChannel& a, const McapChannel& b) {
  return a.schema_id == b.schema_id && a.topic == b.topic &&
         a.message_encoding == b.message_encoding && a.metadata == b.metadata;
}

// Walks records laid end to end. Calls visit(opcode, content, offset) for each; returns false,
// with the offending record's offset in `bad_offset`, when a record runs past the end or visit
// returns false.
template <typename Visit>
bool ForEachRecord(std::span<const std::byte> records, std::size_t& bad_offset, Visit&& visit) {
  std::size_t position = 0;
  while (position < records.size()) {
    const std::size_t remaining = records.size() - position;
    bad_offset = position;
    if (remaining < kRecordPrefixSize) {
      return false;
    }
    ByteReader prefix(records.subspan(position, kRecordPrefixSize));
    const std::uint8_t opcode = prefix.U8();
    const std::uint64_t length = prefix.U64();
    if (length > remaining - kRecordPrefixSize) {
      return false;
    }
    const auto content = records.subspan(position + kRecordPrefixSize, length);
    if (!visit(opcode, content, position)) {
      return false;
    }
    position += kRecordPrefixSize + static_cast<std::size_t>(length);
  }
  return true;
}

}  // namespace

class McapReader::Impl {
 public:
  explicit Impl(const std::filesystem::path& path) : path_(path) {
    ReadFile();
    if (file_.size() < mcap::kMagic.size() ||
        !std::equal(mcap::kMagic.begin(), mcap::kMagic.end(), file_.begin())) {
      throw std::runtime_error("McapReader: '" + path_.string() +
                               "' is not an MCAP file (no MCAP magic at offset 0)");
    }
    decompression_context_.reset(ZSTD_createDCtx());
    if (decompression_context_ == nullptr) {
      throw std::runtime_error("McapReader: cannot create a zstd context for '" + path_.string() +
                               "'");
    }

    SummaryContents summary = ReadTrailer();
    Delivery none;
    ScanDataSection(Pass::kIndex, none);
    // The data section is authoritative; the summary's copies only fill gaps.
    for (McapSchema& schema : summary.schemas) {
      if (schema.id != 0) {
        schemas_.try_emplace(schema.id, std::move(schema));
      }
    }
    for (McapChannel& channel : summary.channels) {
      channels_.try_emplace(channel.id, std::move(channel));
    }
    summary_statistics_ = std::move(summary.statistics);
    FinishScanStatistics();
  }

  std::uint64_t ReadMessages(const std::function<void(const McapMessage&)>& on_message,
                             std::string_view topic) {
    Delivery delivery{&on_message, topic, 0};
    ScanDataSection(Pass::kDeliver, delivery);
    return delivery.delivered;
  }

  McapStatistics Statistics() const {
    if (report_.summary_valid && summary_statistics_.has_value()) {
      return *summary_statistics_;
    }
    return scan_statistics_;
  }

  std::filesystem::path path_;
  std::vector<std::byte> file_;
  std::map<std::uint16_t, McapSchema> schemas_;
  std::map<std::uint16_t, McapChannel> channels_;
  std::vector<McapMetadata> metadata_;
  McapReadReport report_;
  std::string profile_;
  std::string library_;

 private:
  void ReadFile() {
    std::error_code error;
    const std::uintmax_t size = std::filesystem::file_size(path_, error);
    if (error) {
      throw std::runtime_error("McapReader: cannot read '" + path_.string() +
                               "': " + error.message());
    }
    std::ifstream in(path_, std::ios::binary);
    if (!in) {
      throw std::runtime_error("McapReader: cannot open '" + path_.string() + "'");
    }
    file_.resize(static_cast<std::size_t>(size));
    in.read(reinterpret_cast<char*>(file_.data()), static_cast<std::streamsize>(size));
    if (in.gcount() != static_cast<std::streamsize>(size)) {
      throw std::runtime_error("McapReader: short read of '" + path_.string() + "'");
    }
  }

  void Problem(std::string line) {
    if (report_.problems.size() < McapReadReport::kMaxListedProblems) {
      report_.problems.push_back(std::move(line));
    } else {
      ++report_.problems_not_listed;
    }
  }

  // Footer and summary: checked as a whole (bounds, CRC, every record parses) or not used.
  SummaryContents ReadTrailer() {
    SummaryContents summary;
    const std::span<const std::byte> file(file_);
    constexpr std::size_t kMagicSize = mcap::kMagic.size();
    if (file.size() < 2 * kMagicSize + mcap::kFooterRecordSize ||
        !std::equal(mcap::kMagic.begin(), mcap::kMagic.end(), file.end() - kMagicSize)) {
      return summary;
    }
    const std::size_t footer_offset = file.size() - kMagicSize - mcap::kFooterRecordSize;
    ByteReader footer(file.subspan(footer_offset, mcap::kFooterRecordSize));
    if (footer.U8() != static_cast<std::uint8_t>(Opcode::kFooter) ||
        footer.U64() != mcap::kFooterContentSize) {
      return summary;
    }
    trailer_present_ = true;
    const std::uint64_t summary_start = footer.U64();
    const std::uint64_t summary_offset_start = footer.U64();
    const std::uint32_t summary_crc = footer.U32();
    if (summary_start == 0) {
      return summary;  // a file without a summary is valid; statistics come from the scan
    }
    if (summary_start < kMagicSize || summary_start > footer_offset ||
        (summary_offset_start != 0 &&
         (summary_offset_start < summary_start || summary_offset_start > footer_offset))) {
      Problem(At(footer_offset) + "Footer points outside the file (summary_start " +
              std::to_string(summary_start) + ", summary_offset_start " +
              std::to_string(summary_offset_start) + "); summary ignored");
      return summary;
    }
    const auto start = static_cast<std::size_t>(summary_start);
    if (summary_crc != 0) {
      // Covers the summary through the footer's summary_offset_start field.
      const std::size_t crc_end = footer_offset + kRecordPrefixSize + 8 + 8;
      const std::uint32_t computed = Crc32(file.subspan(start, crc_end - start));
      if (computed != summary_crc) {
        Problem(At(start) + "summary CRC " + Hex32(computed) + " does not match the footer's " +
                Hex32(summary_crc) + "; summary ignored");
        return summary;
      }
    }
    std::size_t bad_offset = 0;
    const bool parsed = ForEachRecord(
        file.subspan(start, footer_offset - start), bad_offset,
        [&](std::uint8_t opcode, std::span<const std::byte> content, std::size_t) {
          switch (static_cast<Opcode>(opcode)) {
            case Opcode::kSchema: {
              McapSchema schema;
              const bool ok = ParseSchema(content, schema);
              summary.schemas.push_back(std::move(schema));
              return ok;
            }
            case Opcode::kChannel: {
              McapChannel channel;
              const bool ok = ParseChannel(content, channel);
              summary.channels.push_back(std::move(channel));
              return ok;
            }
            case Opcode::kStatistics: {
              McapStatistics statistics;
              const bool ok = ParseStatistics(content, statistics);
              summary.statistics = std::move(statistics);
              return ok;
            }
            case Opcode::kChunkIndex: {
              ByteReader reader(content);
              reader.U64();  // message_start_time
              reader.U64();  // message_end_time
              const std::uint64_t chunk_start = reader.U64();
              if (!reader.ok() || chunk_start < kMagicSize || chunk_start >= summary_start) {
                return false;
              }
              summary.chunk_starts.push_back(chunk_start);
              return true;
            }
            default:
              return true;
          }
        });
    if (!parsed) {
      Problem(At(start + bad_offset) + "malformed summary record; summary ignored");
      return SummaryContents{};
    }
    std::sort(summary.chunk_starts.begin(), summary.chunk_starts.end());
    chunk_starts_ = summary.chunk_starts;
    report_.summary_valid = true;
    return summary;
  }

  void ScanDataSection(Pass pass, Delivery& delivery) {
    const std::span<const std::byte> file(file_);
    const bool index = pass == Pass::kIndex;
    std::size_t position = mcap::kMagic.size();
    bool first_record = true;
    while (true) {
      const std::size_t remaining = file.size() - position;
      if (remaining == 0) {
        if (index) {
          report_.truncated = true;
          Problem(At(position) + "file ends without a Data End record (cut short); " +
                  "everything before this offset was read");
        }
        return;
      }
      std::uint8_t opcode = 0;
      std::uint64_t length = 0;
      if (remaining >= kRecordPrefixSize) {
        ByteReader prefix(file.subspan(position, kRecordPrefixSize));
        opcode = prefix.U8();
        length = prefix.U64();
      }
      if (remaining < kRecordPrefixSize || length > remaining - kRecordPrefixSize) {
        if (!ResumeAfterBadLength(pass, position, remaining, opcode, length)) {
          return;
        }
        continue;
      }
      const std::size_t record_offset = position;
      const auto content = file.subspan(position + kRecordPrefixSize, length);
      position += kRecordPrefixSize + static_cast<std::size_t>(length);
      if (first_record && index && opcode != static_cast<std::uint8_t>(Opcode::kHeader)) {
        Problem(At(record_offset) + "first record is " + std::string(OpcodeName(opcode)) +
                ", not a Header");
      }
      first_record = false;

      switch (static_cast<Opcode>(opcode)) {
        case Opcode::kHeader:
          if (index) {
            ReadHeader(content, record_offset);
          }
          break;
        case Opcode::kSchema:
        case Opcode::kChannel:
          if (index) {
            AddTableRecord(opcode, content, At(record_offset));
          }
          break;
        case Opcode::kMessage:
          HandleMessage(pass, content, record_offset, delivery);
          break;
        case Opcode::kChunk:
          HandleChunk(pass, content, record_offset, delivery);
          break;
        case Opcode::kMetadata:
          if (index) {
            ReadMetadata(content, record_offset);
          }
          break;
        case Opcode::kAttachment:
          if (index) {
            ++attachment_count_;
          }
          break;
        case Opcode::kDataEnd:
          if (index) {
            CheckDataEnd(content, record_offset);
          }
          return;
        case Opcode::kFooter:
          if (index) {
            Problem(At(record_offset) + "Footer reached without a Data End record");
          }
          return;
        default:
          break;  // message indexes, summary records, unknown records: not needed for a scan
      }
    }
  }

  // A record at `position` does not fit in the file. Without a footer the file was cut short:
  // stop there. With one, its length field is corrupt: resume at the next chunk the summary
  // indexes, if any. Returns whether scanning continues (at the updated `position`).
  bool ResumeAfterBadLength(Pass pass, std::size_t& position, std::size_t remaining,
                            std::uint8_t opcode, std::uint64_t length) {
    const bool index = pass == Pass::kIndex;
    const std::string what = remaining < kRecordPrefixSize
                                 ? "a record prefix needs " + std::to_string(kRecordPrefixSize) +
                                       " bytes but only " + std::to_string(remaining) + " follow"
                                 : "a " + std::string(OpcodeName(opcode)) + " record declares " +
                                       std::to_string(length) + " content bytes but only " +
                                       std::to_string(remaining - kRecordPrefixSize) + " follow";
    if (!trailer_present_) {
      if (index) {
        report_.truncated = true;
        Problem(At(position) + "file cut short: " + what +
                "; everything before this offset was read");
      }
      return false;
    }
    const auto next = std::upper_bound(chunk_starts_.begin(), chunk_starts_.end(), position);
    if (index) {
      if (std::binary_search(chunk_starts_.begin(), chunk_starts_.end(), position)) {
        ++report_.chunks_corrupt;
      }
      Problem(At(position) + what + " though the file ends with a footer (corrupt length)" +
              (next != chunk_starts_.end()
                   ? "; resuming at the next indexed chunk, offset " + std::to_string(*next)
                   : "; rest of the data section skipped"));
    }
    if (next == chunk_starts_.end()) {
      return false;
    }
    position = static_cast<std::size_t>(*next);
    return true;
  }

  void ReadHeader(std::span<const std::byte> content, std::size_t record_offset) {
    if (header_seen_) {
      Problem(At(record_offset) + "second Header record ignored");
      return;
    }
    header_seen_ = true;
    ByteReader reader(content);
    const std::string_view profile = reader.String();
    const std::string_view library = reader.String();
    if (!reader.ok()) {
      Problem(At(record_offset) + "malformed Header record");
      return;
    }
    profile_ = profile;
    library_ = library;
  }

  void ReadMetadata(std::span<const std::byte> content, std::size_t record_offset) {
    ByteReader reader(content);
    McapMetadata metadata;
    metadata.name = reader.String();
    if (!mcap::ReadStringMap(reader, metadata.values)) {
      Problem(At(record_offset) + "malformed Metadata record skipped");
      return;
    }
    metadata_.push_back(std::move(metadata));
  }

  void CheckDataEnd(std::span<const std::byte> content, std::size_t record_offset) {
    report_.data_end_found = true;
    ByteReader reader(content);
    const std::uint32_t stored = reader.U32();
    if (!reader.ok()) {
      Problem(At(record_offset) + "Data End record shorter than its CRC field");
    } else if (stored != 0) {
      // The data section CRC covers every byte before the Data End record.
      const std::uint32_t computed = Crc32(std::span(file_).first(record_offset));
      if (computed != stored) {
        report_.data_section_crc_mismatch = true;
        Problem(At(record_offset) + "data section CRC " + Hex32(computed) +
                " does not match the stored " + Hex32(stored));
      }
    }
    if (!trailer_present_) {
      report_.truncated = true;
      Problem(At(file_.size()) + "file ends after the data section without a footer and " +
              "trailing magic (cut short); all data was read");
    }
  }

  // Schema or Channel record, from the data section or a chunk (index pass only).
  void AddTableRecord(std::uint8_t opcode, std::span<const std::byte> content,
                      const std::string& where) {
    if (opcode == static_cast<std::uint8_t>(Opcode::kSchema)) {
      McapSchema schema;
      if (!ParseSchema(content, schema)) {
        Problem(where + "malformed Schema record skipped");
      } else if (schema.id == 0) {
        Problem(where + "Schema with id 0 ignored (the id is reserved)");
      } else if (const auto [it, added] = schemas_.try_emplace(schema.id, schema);
                 !added && !SameSchema(it->second, schema)) {
        Problem(where + "Schema " + std::to_string(schema.id) +
                " redefined differently; the first definition is kept");
      }
      return;
    }
    McapChannel channel;
    if (!ParseChannel(content, channel)) {
      Problem(where + "malformed Channel record skipped");
    } else if (const auto [it, added] = channels_.try_emplace(channel.id, channel);
               !added && !SameChannel(it->second, channel)) {
      Problem(where + "Channel " + std::to_string(channel.id) +
              " redefined differently; the first definition is kept");
    }
  }

  void HandleMessage(Pass pass, std::span<const std::byte> content, std::size_t record_offset,
                     Delivery& delivery) {
    MessageFields message;
    if (!ParseMessage(content, message)) {
      if (pass == Pass::kIndex) {
        Problem(At(record_offset) + "Message record shorter than its fixed fields skipped");
      }
      return;
    }
    if (pass == Pass::kIndex) {
      ChannelTally& tally = tallies_[message.channel_id];
      if (tally.count == 0) {
        tally.start_time = tally.end_time = message.log_time;
      } else {
        tally.start_time = std::min(tally.start_time, message.log_time);
        tally.end_time = std::max(tally.end_time, message.log_time);
      }
      ++tally.count;
      return;
    }
    const auto channel = channels_.find(message.channel_id);
    if (channel == channels_.end()) {
      return;  // reported once by FinishScanStatistics()
    }
    if (!delivery.topic.empty() && channel->second.topic != delivery.topic) {
      return;
    }
    (*delivery.on_message)(McapMessage{&channel->second, message.sequence, message.log_time,
                                       message.publish_time, message.data});
    ++delivery.delivered;
  }

  void HandleChunk(Pass pass, std::span<const std::byte> content, std::size_t record_offset,
                   Delivery& delivery) {
    const bool index = pass == Pass::kIndex;
    if (!index && skipped_chunks_.contains(record_offset)) {
      return;
    }
    if (index) {
      ++scanned_chunk_count_;
    }
    ByteReader reader(content);
    reader.U64();  // message_start_time: recomputed from the messages
    reader.U64();  // message_end_time
    const std::uint64_t uncompressed_size = reader.U64();
    const std::uint32_t uncompressed_crc = reader.U32();
    const std::string_view compression = reader.String();
    const auto compressed = reader.Bytes(reader.U64());
    if (!reader.ok()) {
      SkipChunk(pass, record_offset, "its fields run past the end of the record", false);
      return;
    }
    std::span<const std::byte> records;
    std::string error;
    const Decoded decoded = Decode(compression, compressed, uncompressed_size, records, error);
    if (decoded != Decoded::kOk) {
      SkipChunk(pass, record_offset, error, decoded == Decoded::kUnsupported);
      return;
    }

    if (index) {
      if (uncompressed_crc != 0) {
        const std::uint32_t computed = Crc32(records);
        if (computed != uncompressed_crc) {
          SkipChunk(pass, record_offset,
                    "CRC of the uncompressed records " + Hex32(computed) +
                        " does not match the stored " + Hex32(uncompressed_crc),
                    false);
          return;
        }
      }
      // All inner records must be well-formed before any of them is used, so that a damaged
      // chunk is skipped as a whole.
      std::size_t bad_offset = 0;
      std::string why = "record runs past the end of the chunk";
      const bool valid =
          ForEachRecord(records, bad_offset,
                        [&](std::uint8_t opcode, std::span<const std::byte> inner, std::size_t) {
                          return ValidChunkRecord(opcode, inner, why);
                        });
      if (!valid) {
        SkipChunk(pass, record_offset,
                  "record at uncompressed offset " + std::to_string(bad_offset) + ": " + why,
                  false);
        return;
      }
      ++report_.chunks_read;
    }

    std::size_t unused_offset = 0;
    ForEachRecord(records, unused_offset,
                  [&](std::uint8_t opcode, std::span<const std::byte> inner, std::size_t offset) {
                    if (opcode == static_cast<std::uint8_t>(Opcode::kMessage)) {
                      HandleMessage(pass, inner, record_offset, delivery);
                    } else if (index && (opcode == static_cast<std::uint8_t>(Opcode::kSchema) ||
                                         opcode == static_cast<std::uint8_t>(Opcode::kChannel))) {
                      AddTableRecord(opcode, inner,
                                     At(record_offset) + "in chunk, at uncompressed offset " +
                                         std::to_string(offset) + ": ");
                    }
                    return true;
                  });
  }

  static bool ValidChunkRecord(std::uint8_t opcode, std::span<const std::byte> content,
                               std::string& why) {
    switch (static_cast<Opcode>(opcode)) {
      case Opcode::kMessage:
        if (content.size() < mcap::kMessageFixedSize) {
          why = "Message record shorter than its fixed fields";
          return false;
        }
        return true;
      case Opcode::kSchema: {
        McapSchema schema;
        if (!ParseSchema(content, schema)) {
          why = "malformed Schema record";
          return false;
        }
        return true;
      }
      case Opcode::kChannel: {
        McapChannel channel;
        if (!ParseChannel(content, channel)) {
          why = "malformed Channel record";
          return false;
        }
        return true;
      }
      default:
        return true;  // the spec allows only the above in chunks; others are ignored
    }
  }

  // Uncompressed records of a chunk, in `records` (pointing into the file or chunk_buffer_).
  Decoded Decode(std::string_view compression, std::span<const std::byte> compressed,
                 std::uint64_t uncompressed_size, std::span<const std::byte>& records,
                 std::string& error) {
    if (compression.empty()) {
      if (compressed.size() != uncompressed_size) {
        error = "uncompressed chunk holds " + std::to_string(compressed.size()) +
                " bytes but declares " + std::to_string(uncompressed_size);
        return Decoded::kCorrupt;
      }
      records = compressed;
      return Decoded::kOk;
    }
    if (compression != "zstd") {
      error = "compression '" + std::string(compression) + "' is not supported";
      return Decoded::kUnsupported;
    }
    if (uncompressed_size > kMaxChunkUncompressedBytes) {
      error = "declares " + std::to_string(uncompressed_size) +
              " uncompressed bytes, more than the reader accepts";
      return Decoded::kCorrupt;
    }
    // Before allocating uncompressed_size bytes, compare it with the sizes the zstd frames
    // declare (writers normally record them), so that a corrupt size field cannot make us
    // allocate up to the limit.
    std::uint64_t declared_size = 0;
    bool sizes_known = true;
    for (std::size_t at = 0; at < compressed.size();) {
      const auto frame = compressed.subspan(at);
      const unsigned long long content_size = ZSTD_getFrameContentSize(frame.data(), frame.size());
      const std::size_t frame_length = ZSTD_findFrameCompressedSize(frame.data(), frame.size());
      if (content_size == ZSTD_CONTENTSIZE_ERROR || ZSTD_isError(frame_length) != 0) {
        error = "zstd: no valid frame at compressed offset " + std::to_string(at);
        return Decoded::kCorrupt;
      }
      if (content_size == ZSTD_CONTENTSIZE_UNKNOWN) {
        sizes_known = false;
      } else {
        declared_size += content_size;
      }
      at += frame_length;
    }
    if (sizes_known && declared_size != uncompressed_size) {
      error = "zstd frames hold " + std::to_string(declared_size) +
              " bytes but the chunk declares " + std::to_string(uncompressed_size);
      return Decoded::kCorrupt;
    }
    const auto size = static_cast<std::size_t>(uncompressed_size);
    if (chunk_buffer_.size() < std::max<std::size_t>(size, 1)) {
      chunk_buffer_.resize(std::max<std::size_t>(size, 1));
    }
    const std::size_t produced =
        ZSTD_decompressDCtx(decompression_context_.get(), chunk_buffer_.data(), size,
                            compressed.data(), compressed.size());
    if (ZSTD_isError(produced) != 0) {
      error = std::string("zstd: ") + ZSTD_getErrorName(produced);
      return Decoded::kCorrupt;
    }
    if (produced != size) {
      error = "zstd produced " + std::to_string(produced) + " bytes but the chunk declares " +
              std::to_string(uncompressed_size);
      return Decoded::kCorrupt;
    }
    records = std::span<const std::byte>(chunk_buffer_.data(), size);
    return Decoded::kOk;
  }

  void SkipChunk(Pass pass, std::size_t record_offset, const std::string& why, bool unsupported) {
    if (pass != Pass::kIndex) {
      return;
    }
    skipped_chunks_.insert(record_offset);
    if (unsupported) {
      ++report_.chunks_unsupported;
    } else {
      ++report_.chunks_corrupt;
    }
    Problem(At(record_offset) + "Chunk skipped: " + why);
  }

  void FinishScanStatistics() {
    McapStatistics statistics;
    bool any = false;
    for (const auto& [channel_id, tally] : tallies_) {
      if (!channels_.contains(channel_id)) {
        Problem(std::to_string(tally.count) + " messages on channel id " +
                std::to_string(channel_id) + ", which has no Channel record, are not delivered");
        continue;
      }
      statistics.message_count += tally.count;
      statistics.channel_message_counts[channel_id] = tally.count;
      statistics.message_start_time_ns =
          any ? std::min(statistics.message_start_time_ns, tally.start_time) : tally.start_time;
      statistics.message_end_time_ns =
          any ? std::max(statistics.message_end_time_ns, tally.end_time) : tally.end_time;
      any = true;
    }
    statistics.chunk_count = scanned_chunk_count_;
    statistics.schema_count = static_cast<std::uint16_t>(
        std::min<std::size_t>(schemas_.size(), std::numeric_limits<std::uint16_t>::max()));
    statistics.channel_count = static_cast<std::uint32_t>(channels_.size());
    statistics.attachment_count = attachment_count_;
    statistics.metadata_count = static_cast<std::uint32_t>(metadata_.size());
    statistics.from_summary = false;
    scan_statistics_ = std::move(statistics);
  }

  std::unique_ptr<ZSTD_DCtx, DecompressionContextDeleter> decompression_context_;
  std::vector<std::byte> chunk_buffer_;  // decompressed records of the current chunk
  bool trailer_present_ = false;         // footer and trailing magic at the end of the file
  bool header_seen_ = false;
  std::vector<std::uint64_t> chunk_starts_;  // from a valid summary, sorted
  std::set<std::size_t> skipped_chunks_;     // offsets of chunks the index pass rejected
  std::map<std::uint16_t, ChannelTally> tallies_;
  std::uint32_t scanned_chunk_count_ = 0;
  std::uint32_t attachment_count_ = 0;
  std::optional<McapStatistics> summary_statistics_;
  McapStatistics scan_statistics_;
};

McapReader::McapReader(const std::filesystem::path& path) : impl_(std::make_unique<Impl>(path)) {}

McapReader::~McapReader() = default;

const std::map<std::uint16_t, McapSchema>& McapReader::schemas() const {
  return impl_->schemas_;
}

const std::map<std::uint16_t, McapChannel>& McapReader::channels() const {
  return impl_->channels_;
}

const std::vector<McapMetadata>& McapReader::metadata() const {
  return impl_->metadata_;
}

std::uint64_t McapReader::ReadMessages(const std::function<void(const McapMessage&)>& on_message,
                                       std::string_view topic) {
  return impl_->ReadMessages(on_message, topic);
}

McapStatistics McapReader::Statistics() {
  return impl_->Statistics();
}

const McapReadReport& McapReader::report() const {
  return impl_->report_;
}

std::string_view McapReader::profile() const {
  return impl_->profile_;
}

std::string_view McapReader::library() const {
  return impl_->library_;
}

const std::filesystem::path& McapReader::path() const {
  return impl_->path_;
}

}  // namespace ace::io
