// McapWriter: serializes records as the MCAP specification lays them out and keeps the running
// CRCs and indexes needed for the data end record, the summary and the footer. The file layout is
// described in docs/logs.md.
#include "ace/io/mcap_writer.hpp"

#include <zstd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

#include "ace/core/crc32.hpp"
#include "mcap_records.hpp"

// ACE_VERSION is the project version, defined by src/io/CMakeLists.txt.

namespace ace::io {
namespace {

using core::Crc32;

using mcap::BeginRecord;
using mcap::Buffer;
using mcap::EndRecord;
using mcap::Opcode;
using mcap::PutString;
using mcap::PutU16;
using mcap::PutU32;
using mcap::PutU64;

constexpr std::string_view kLibrary = "ace " ACE_VERSION;
// Reserved up front so the chunk index does not reallocate for the first ~600 chunks.
constexpr std::size_t kChunkIndexReserveBytes = 64 * 1024;
// Scratch for single records (headers, indexes, metadata); grows for larger ones.
constexpr std::size_t kRecordReserveBytes = 4096;
// The chunk buffer is reserved up to this size; a larger chunk_size grows it on first use.
constexpr std::uint64_t kMaxChunkReserveBytes = 64u << 20;

struct FileCloser {
  void operator()(std::FILE* file) const { std::fclose(file); }
};

struct CompressionContextDeleter {
  void operator()(ZSTD_CCtx* context) const { ZSTD_freeCCtx(context); }
};

struct ChannelState {
  Buffer record;  // the serialized Channel record, written to the data section and the summary
  std::uint32_t next_sequence = 0;
  std::uint64_t message_count = 0;
  // Message Index entries (log_time, offset in the uncompressed chunk) for the open chunk,
  // already little-endian; cleared, not freed, when the chunk is written.
  Buffer index_entries;
  bool in_open_chunk = false;
};

struct SummaryGroup {
  Opcode opcode;
  std::uint64_t start;
  std::uint64_t length;
};

}  // namespace

class McapWriter::Impl {
 public:
  Impl(const std::filesystem::path& path, McapWriterOptions options)
      : path_(path), options_(std::move(options)) {
    if (options_.compression == McapCompression::kZstd) {
      compression_context_.reset(ZSTD_createCCtx());
      if (compression_context_ == nullptr) {
        throw std::runtime_error("McapWriter: cannot create a zstd context for '" + path_.string() +
                                 "'");
      }
      // zstd would clamp an out-of-range level silently; a typo in a config should not pass.
      if (options_.zstd_level < ZSTD_minCLevel() || options_.zstd_level > ZSTD_maxCLevel()) {
        throw std::invalid_argument(
            "McapWriter: zstd level " + std::to_string(options_.zstd_level) + " for '" +
            path_.string() + "' is outside [" + std::to_string(ZSTD_minCLevel()) + ", " +
            std::to_string(ZSTD_maxCLevel()) + "]");
      }
      const std::size_t result = ZSTD_CCtx_setParameter(
          compression_context_.get(), ZSTD_c_compressionLevel, options_.zstd_level);
      if (ZSTD_isError(result) != 0) {
        throw std::invalid_argument("McapWriter: zstd rejected level " +
                                    std::to_string(options_.zstd_level) + ": " +
                                    ZSTD_getErrorName(result));
      }
    }
    file_.reset(std::fopen(path_.c_str(), "wb"));
    if (file_ == nullptr) {
      throw std::runtime_error("McapWriter: cannot create '" + path_.string() +
                               "': " + std::strerror(errno));
    }
    chunk_.reserve(static_cast<std::size_t>(std::min(options_.chunk_size, kMaxChunkReserveBytes)) +
                   4096);
    chunk_indexes_.reserve(kChunkIndexReserveBytes);
    record_.reserve(kRecordReserveBytes);

    mcap::PutBytes(record_, mcap::kMagic);
    const std::size_t length_position = BeginRecord(record_, Opcode::kHeader);
    PutString(record_, options_.profile);
    PutString(record_, kLibrary);
    EndRecord(record_, length_position);
    Emit(record_);
    Flush();
  }

  std::uint16_t AddSchema(std::string_view name, std::string_view encoding,
                          std::span<const std::byte> data) {
    RequireOpen("AddSchema");
    if (schemas_.size() >= std::numeric_limits<std::uint16_t>::max()) {
      throw std::length_error("McapWriter: more than 65535 schemas in '" + path_.string() + "'");
    }
    const auto id = static_cast<std::uint16_t>(schemas_.size() + 1);
    Buffer record;
    const std::size_t length_position = BeginRecord(record, Opcode::kSchema);
    PutU16(record, id);
    PutString(record, name);
    PutString(record, encoding);
    PutU32(record, mcap::CheckedLength32(data.size()));
    mcap::PutBytes(record, data);
    EndRecord(record, length_position);
    Emit(record);
    Flush();
    schemas_.push_back(std::move(record));
    return id;
  }

  std::uint16_t AddChannel(std::uint16_t schema_id, std::string_view topic,
                           std::string_view message_encoding,
                           const std::map<std::string, std::string>& metadata) {
    RequireOpen("AddChannel");
    if (schema_id > schemas_.size()) {
      throw std::invalid_argument("McapWriter::AddChannel: unknown schema id " +
                                  std::to_string(schema_id) + " for topic '" + std::string(topic) +
                                  "' in '" + path_.string() + "'");
    }
    if (channels_.size() >= std::numeric_limits<std::uint16_t>::max()) {
      throw std::length_error("McapWriter: more than 65535 channels in '" + path_.string() + "'");
    }
    const auto id = static_cast<std::uint16_t>(channels_.size() + 1);
    ChannelState channel;
    const std::size_t length_position = BeginRecord(channel.record, Opcode::kChannel);
    PutU16(channel.record, id);
    PutU16(channel.record, schema_id);
    PutString(channel.record, topic);
    PutString(channel.record, message_encoding);
    mcap::PutStringMap(channel.record, metadata);
    EndRecord(channel.record, length_position);
    Emit(channel.record);
    Flush();
    channels_.push_back(std::move(channel));
    return id;
  }

  void Write(std::uint16_t channel_id, std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
             std::span<const std::byte> data) {
    RequireOpen("Write");
    if (channel_id == 0 || channel_id > channels_.size()) {
      throw std::invalid_argument("McapWriter::Write: unknown channel id " +
                                  std::to_string(channel_id) + " in '" + path_.string() + "'");
    }
    ChannelState& channel = channels_[channel_id - 1];
    const std::uint64_t offset_in_chunk = chunk_.size();
    mcap::PutOpcode(chunk_, Opcode::kMessage);
    PutU64(chunk_, mcap::kMessageFixedSize + data.size());
    PutU16(chunk_, channel_id);
    PutU32(chunk_, channel.next_sequence++);
    PutU64(chunk_, log_time_ns);
    PutU64(chunk_, publish_time_ns);
    mcap::PutBytes(chunk_, data);

    if (!channel.in_open_chunk) {
      channel.in_open_chunk = true;
      chunk_channels_.push_back(channel_id);
    }
    PutU64(channel.index_entries, log_time_ns);
    PutU64(channel.index_entries, offset_in_chunk);

    if (chunk_message_count_ == 0) {
      chunk_start_time_ = chunk_end_time_ = log_time_ns;
    } else {
      chunk_start_time_ = std::min(chunk_start_time_, log_time_ns);
      chunk_end_time_ = std::max(chunk_end_time_, log_time_ns);
    }
    if (message_count_ == 0) {
      start_time_ = end_time_ = log_time_ns;
    } else {
      start_time_ = std::min(start_time_, log_time_ns);
      end_time_ = std::max(end_time_, log_time_ns);
    }
    ++chunk_message_count_;
    ++channel.message_count;
    ++message_count_;

    if (chunk_.size() >= options_.chunk_size) {
      WriteChunk();
    }
  }

  void AddMetadata(std::string_view name, const std::map<std::string, std::string>& values) {
    RequireOpen("AddMetadata");
    record_.clear();
    const std::size_t length_position = BeginRecord(record_, Opcode::kMetadata);
    PutString(record_, name);
    mcap::PutStringMap(record_, values);
    EndRecord(record_, length_position);

    const std::size_t index_position = BeginRecord(metadata_indexes_, Opcode::kMetadataIndex);
    PutU64(metadata_indexes_, position_);
    PutU64(metadata_indexes_, record_.size());
    PutString(metadata_indexes_, name);
    EndRecord(metadata_indexes_, index_position);
    ++metadata_count_;

    Emit(record_);
    Flush();
  }

  void Close() {
    if (file_ == nullptr) {
      return;
    }
    try {
      WriteChunk();
      WriteDataEnd();
      WriteSummaryAndFooter();
    } catch (...) {
      file_.reset();
      throw;
    }
    std::FILE* file = file_.release();
    if (std::fclose(file) != 0) {
      throw std::runtime_error("McapWriter: closing '" + path_.string() +
                               "' failed: " + std::strerror(errno));
    }
  }

  std::uint64_t messages_written() const { return message_count_; }
  std::uint64_t bytes_written() const { return position_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  void RequireOpen(const char* operation) const {
    if (file_ == nullptr) {
      throw std::logic_error(std::string("McapWriter::") + operation + " after Close() on '" +
                             path_.string() + "'");
    }
  }

  // Every byte of the file passes here, so the running CRC covers exactly what was written.
  void Emit(std::span<const std::byte> bytes) {
    if (bytes.empty()) {
      return;
    }
    if (std::fwrite(bytes.data(), 1, bytes.size(), file_.get()) != bytes.size()) {
      Fail("write");
    }
    crc_ = Crc32(bytes, crc_);
    position_ += bytes.size();
  }

  // Pushes the stdio buffer to the OS, so that a process crash loses at most the open chunk.
  void Flush() {
    if (std::fflush(file_.get()) != 0) {
      Fail("flush");
    }
  }

  [[noreturn]] void Fail(const char* operation) const {
    throw std::runtime_error("McapWriter: " + std::string(operation) + " to '" + path_.string() +
                             "' failed: " + std::strerror(errno));
  }

  // Writes the open chunk (if it holds a message), its Message Index records, and records its
  // Chunk Index for the summary.
  void WriteChunk() {
    if (chunk_message_count_ == 0) {
      return;
    }
    const std::uint32_t uncompressed_crc = Crc32(chunk_);
    std::span<const std::byte> records = chunk_;
    std::string_view compression;
    if (options_.compression == McapCompression::kZstd) {
      const std::size_t bound = ZSTD_compressBound(chunk_.size());
      if (compressed_.size() < bound) {
        compressed_.resize(bound);
      }
      const std::size_t size = ZSTD_compress2(compression_context_.get(), compressed_.data(),
                                              compressed_.size(), chunk_.data(), chunk_.size());
      if (ZSTD_isError(size) != 0) {
        throw std::runtime_error("McapWriter: zstd compression failed for '" + path_.string() +
                                 "': " + ZSTD_getErrorName(size));
      }
      records = std::span<const std::byte>(compressed_.data(), size);
      compression = "zstd";
    }

    const std::uint64_t chunk_start = position_;
    record_.clear();
    const std::size_t length_position = BeginRecord(record_, Opcode::kChunk);
    PutU64(record_, chunk_start_time_);
    PutU64(record_, chunk_end_time_);
    PutU64(record_, chunk_.size());
    PutU32(record_, uncompressed_crc);
    PutString(record_, compression);
    PutU64(record_, records.size());
    // The content length covers the records emitted right after this header.
    mcap::PatchLittleEndian(record_, length_position,
                            record_.size() - length_position - 8 + records.size(), 8);
    Emit(record_);
    Emit(records);
    const std::uint64_t chunk_length = position_ - chunk_start;

    const std::uint64_t message_index_start = position_;
    for (const std::uint16_t channel_id : chunk_channels_) {
      const ChannelState& channel = channels_[channel_id - 1];
      record_.clear();
      mcap::PutOpcode(record_, Opcode::kMessageIndex);
      PutU64(record_, MessageIndexContentSize(channel));
      PutU16(record_, channel_id);
      PutU32(record_, mcap::CheckedLength32(channel.index_entries.size()));
      Emit(record_);
      Emit(channel.index_entries);
    }
    const std::uint64_t message_index_length = position_ - message_index_start;

    const std::size_t index_position = BeginRecord(chunk_indexes_, Opcode::kChunkIndex);
    PutU64(chunk_indexes_, chunk_start_time_);
    PutU64(chunk_indexes_, chunk_end_time_);
    PutU64(chunk_indexes_, chunk_start);
    PutU64(chunk_indexes_, chunk_length);
    // message_index_offsets: Map<u16, u64>, 10 bytes per entry.
    PutU32(chunk_indexes_, mcap::CheckedLength32(chunk_channels_.size() * (2 + 8)));
    std::uint64_t message_index_offset = message_index_start;
    for (const std::uint16_t channel_id : chunk_channels_) {
      PutU16(chunk_indexes_, channel_id);
      PutU64(chunk_indexes_, message_index_offset);
      message_index_offset +=
          mcap::kRecordPrefixSize + MessageIndexContentSize(channels_[channel_id - 1]);
    }
    PutU64(chunk_indexes_, message_index_length);
    PutString(chunk_indexes_, compression);
    PutU64(chunk_indexes_, records.size());
    PutU64(chunk_indexes_, chunk_.size());
    EndRecord(chunk_indexes_, index_position);
    ++chunk_count_;

    for (const std::uint16_t channel_id : chunk_channels_) {
      ChannelState& channel = channels_[channel_id - 1];
      channel.index_entries.clear();
      channel.in_open_chunk = false;
    }
    chunk_channels_.clear();
    chunk_.clear();
    chunk_message_count_ = 0;
    Flush();
  }

  static std::uint64_t MessageIndexContentSize(const ChannelState& channel) {
    return 2 + 4 + channel.index_entries.size();
  }

  void WriteDataEnd() {
    // The data section CRC covers every byte before the Data End record, magic and header too.
    const std::uint32_t data_section_crc = crc_;
    record_.clear();
    const std::size_t length_position = BeginRecord(record_, Opcode::kDataEnd);
    PutU32(record_, data_section_crc);
    EndRecord(record_, length_position);
    Emit(record_);
  }

  void WriteSummaryAndFooter() {
    const std::uint64_t summary_start = position_;
    crc_ = 0;  // from here on the running CRC is the summary CRC
    std::array<SummaryGroup, 5> groups{};
    std::size_t group_count = 0;
    auto emit_group = [&](Opcode opcode, auto&& emit_records) {
      const std::uint64_t start = position_;
      emit_records();
      if (position_ > start) {
        groups[group_count++] = {opcode, start, position_ - start};
      }
    };

    emit_group(Opcode::kSchema, [&] {
      for (const Buffer& schema : schemas_) {
        Emit(schema);
      }
    });
    emit_group(Opcode::kChannel, [&] {
      for (const ChannelState& channel : channels_) {
        Emit(channel.record);
      }
    });
    emit_group(Opcode::kStatistics, [&] {
      record_.clear();
      const std::size_t length_position = BeginRecord(record_, Opcode::kStatistics);
      PutU64(record_, message_count_);
      PutU16(record_, static_cast<std::uint16_t>(schemas_.size()));
      PutU32(record_, static_cast<std::uint32_t>(channels_.size()));
      PutU32(record_, 0);  // attachment_count: we write no attachments
      PutU32(record_, metadata_count_);
      PutU32(record_, chunk_count_);
      PutU64(record_, start_time_);
      PutU64(record_, end_time_);
      const std::size_t counts_position = mcap::BeginPrefixed32(record_);
      for (std::size_t i = 0; i < channels_.size(); ++i) {
        if (channels_[i].message_count > 0) {
          PutU16(record_, static_cast<std::uint16_t>(i + 1));
          PutU64(record_, channels_[i].message_count);
        }
      }
      mcap::EndPrefixed32(record_, counts_position);
      EndRecord(record_, length_position);
      Emit(record_);
    });
    emit_group(Opcode::kChunkIndex, [&] { Emit(chunk_indexes_); });
    emit_group(Opcode::kMetadataIndex, [&] { Emit(metadata_indexes_); });

    const std::uint64_t summary_offset_start = position_;
    for (std::size_t i = 0; i < group_count; ++i) {
      record_.clear();
      const std::size_t length_position = BeginRecord(record_, Opcode::kSummaryOffset);
      mcap::PutOpcode(record_, groups[i].opcode);  // group_opcode
      PutU64(record_, groups[i].start);
      PutU64(record_, groups[i].length);
      EndRecord(record_, length_position);
      Emit(record_);
    }

    // The summary CRC runs from the summary start through the footer's summary_offset_start.
    record_.clear();
    mcap::PutOpcode(record_, Opcode::kFooter);
    PutU64(record_, mcap::kFooterContentSize);
    PutU64(record_, summary_start);
    PutU64(record_, summary_offset_start);
    Emit(record_);
    const std::uint32_t summary_crc = crc_;
    record_.clear();
    PutU32(record_, summary_crc);
    mcap::PutBytes(record_, mcap::kMagic);
    Emit(record_);
    Flush();
  }

  std::filesystem::path path_;
  McapWriterOptions options_;
  std::unique_ptr<std::FILE, FileCloser> file_;
  std::unique_ptr<ZSTD_CCtx, CompressionContextDeleter> compression_context_;

  std::uint64_t position_ = 0;  // bytes emitted so far
  std::uint32_t crc_ = 0;       // data section CRC, then summary CRC

  std::vector<Buffer> schemas_;         // serialized Schema records, id = index + 1
  std::vector<ChannelState> channels_;  // id = index + 1

  Buffer record_;                              // scratch for one record
  Buffer chunk_;                               // uncompressed records of the open chunk
  Buffer compressed_;                          // zstd output, kept at its largest size
  std::vector<std::uint16_t> chunk_channels_;  // channels of the open chunk, first use order
  std::uint64_t chunk_message_count_ = 0;
  std::uint64_t chunk_start_time_ = 0;
  std::uint64_t chunk_end_time_ = 0;

  Buffer chunk_indexes_;     // serialized Chunk Index records for the summary
  Buffer metadata_indexes_;  // serialized Metadata Index records for the summary
  std::uint64_t message_count_ = 0;
  std::uint64_t start_time_ = 0;
  std::uint64_t end_time_ = 0;
  std::uint32_t chunk_count_ = 0;
  std::uint32_t metadata_count_ = 0;
};

McapWriter::McapWriter(const std::filesystem::path& path, McapWriterOptions options)
    : impl_(std::make_unique<Impl>(path, std::move(options))) {}

McapWriter::~McapWriter() {
  try {
    impl_->Close();
  } catch (...) {
    // A destructor cannot report the failure; callers who care call Close() themselves.
  }
}

std::uint16_t McapWriter::AddSchema(std::string_view name, std::string_view encoding,
                                    std::span<const std::byte> data) {
  return impl_->AddSchema(name, encoding, data);
}

std::uint16_t McapWriter::AddChannel(std::uint16_t schema_id, std::string_view topic,
                                     std::string_view message_encoding,
                                     const std::map<std::string, std::string>& metadata) {
  return impl_->AddChannel(schema_id, topic, message_encoding, metadata);
}

void McapWriter::Write(std::uint16_t channel_id, std::uint64_t log_time_ns,
                       std::uint64_t publish_time_ns, std::span<const std::byte> data) {
  impl_->Write(channel_id, log_time_ns, publish_time_ns, data);
}

void McapWriter::AddMetadata(std::string_view name,
                             const std::map<std::string, std::string>& values) {
  impl_->AddMetadata(name, values);
}

void McapWriter::Close() {
  impl_->Close();
}

std::uint64_t McapWriter::messages_written() const {
  return impl_->messages_written();
}

std::uint64_t McapWriter::bytes_written() const {
  return impl_->bytes_written();
}

const std::filesystem::path& McapWriter::path() const {
  return impl_->path();
}

}  // namespace ace::io
