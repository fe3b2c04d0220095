#include "ace/spin/gcs_link.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <system_error>
#include <type_traits>

#include "ace/core/crc32.hpp"

namespace ace::spin {
namespace {

constexpr std::array<std::uint8_t, 4> kMagic = {'A', 'G', 'C', 'S'};
constexpr std::uint8_t kVersion = 1;
constexpr std::size_t kCrcOffset = 44;
constexpr std::uint8_t kTrackingFlag = 0x01;
constexpr std::uint8_t kWithinLimitsFlag = 0x02;

template <class T>
void PutLe(std::uint8_t* p, T value) {
  const auto u = static_cast<std::make_unsigned_t<T>>(value);
  for (std::size_t i = 0; i < sizeof(T); ++i)
    p[i] = static_cast<std::uint8_t>(u >> (8 * i));
}

template <class T>
T GetLe(const std::uint8_t* p) {
  std::make_unsigned_t<T> u = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i)
    u = static_cast<std::make_unsigned_t<T>>(
        u | (static_cast<std::make_unsigned_t<T>>(p[i]) << (8 * i)));
  return static_cast<T>(u);
}

void PutFloat(std::uint8_t* p, double value) {
  // Beyond float's range the conversion is undefined: such a value goes out as an infinity of
  // its sign, which the decoder refuses.
  constexpr double kMax = std::numeric_limits<float>::max();
  const float f = std::abs(value) <= kMax || std::isnan(value)
                      ? static_cast<float>(value)
                      : std::copysign(std::numeric_limits<float>::infinity(),
                                      static_cast<float>(value > 0.0 ? 1.0 : -1.0));
  PutLe(p, std::bit_cast<std::uint32_t>(f));
}
double GetFloat(const std::uint8_t* p) {
  return static_cast<double>(std::bit_cast<float>(GetLe<std::uint32_t>(p)));
}

std::uint32_t CrcOf(const std::uint8_t* bytes) {
  return core::Crc32(std::as_bytes(std::span(bytes, kCrcOffset)));
}

sockaddr_in ParseAddress(const std::string& address, std::uint16_t port, const char* what) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  if (inet_pton(AF_INET, address.c_str(), &a.sin_addr) != 1)
    throw std::system_error(EINVAL, std::generic_category(),
                            std::string(what) + ": not an IPv4 address: " + address);
  return a;
}

std::system_error SocketError(const char* what, const std::string& address, std::uint16_t port) {
  return std::system_error(errno, std::generic_category(),
                           std::string(what) + " " + address + ":" + std::to_string(port));
}

}  // namespace

const char* ToString(GcsLinkError error) {
  switch (error) {
    case GcsLinkError::kNone:
      return "none";
    case GcsLinkError::kBadLength:
      return "bad_length";
    case GcsLinkError::kBadMagic:
      return "bad_magic";
    case GcsLinkError::kUnsupportedVersion:
      return "unsupported_version";
    case GcsLinkError::kBadCrc:
      return "bad_crc";
    case GcsLinkError::kBadValue:
      return "bad_value";
  }
  return "unknown";
}

GcsCommandDatagram ToDatagram(const GazeCommand& command, std::uint8_t unit, std::uint32_t sequence,
                              std::int64_t sent_ns) {
  GcsCommandDatagram d;
  d.unit = unit;
  d.sequence = sequence;
  d.sent_ns = sent_ns;
  d.tracking = command.tracking;
  d.within_limits = command.within_limits;
  d.state = command.state;
  d.rate = command.rate;
  return d;
}

GazeCommand ToCommand(const GcsCommandDatagram& d) {
  GazeCommand c;
  c.t = static_cast<double>(d.sent_ns) * 1e-9;
  c.state = d.state;
  c.rate = d.rate;
  c.tracking = d.tracking;
  c.within_limits = d.within_limits;
  return c;
}

void EncodeGcsCommand(const GcsCommandDatagram& c, std::span<std::uint8_t, kGcsCommandBytes> out) {
  std::uint8_t* p = out.data();
  std::memcpy(p, kMagic.data(), kMagic.size());
  p[4] = kVersion;
  p[5] = c.unit;
  p[6] = static_cast<std::uint8_t>((c.tracking ? kTrackingFlag : 0) |
                                   (c.within_limits ? kWithinLimitsFlag : 0));
  p[7] = 0;
  PutLe(p + 8, c.sequence);
  PutLe(p + 12, c.sent_ns);
  PutFloat(p + 20, c.state.mirror[0]);
  PutFloat(p + 24, c.state.mirror[1]);
  PutFloat(p + 28, c.state.focus);
  PutFloat(p + 32, c.rate.mirror[0]);
  PutFloat(p + 36, c.rate.mirror[1]);
  PutFloat(p + 40, c.rate.focus);
  PutLe(p + kCrcOffset, CrcOf(p));
}

GcsLinkError DecodeGcsCommand(std::span<const std::uint8_t> datagram, GcsCommandDatagram& out) {
  if (datagram.size() != kGcsCommandBytes) return GcsLinkError::kBadLength;
  const std::uint8_t* p = datagram.data();
  if (std::memcmp(p, kMagic.data(), kMagic.size()) != 0) return GcsLinkError::kBadMagic;
  if (p[4] != kVersion) return GcsLinkError::kUnsupportedVersion;
  if (GetLe<std::uint32_t>(p + kCrcOffset) != CrcOf(p)) return GcsLinkError::kBadCrc;
  if ((p[6] & ~(kTrackingFlag | kWithinLimitsFlag)) != 0 || p[7] != 0)
    return GcsLinkError::kBadValue;
  GcsCommandDatagram c;
  c.unit = p[5];
  c.tracking = (p[6] & kTrackingFlag) != 0;
  c.within_limits = (p[6] & kWithinLimitsFlag) != 0;
  c.sequence = GetLe<std::uint32_t>(p + 8);
  c.sent_ns = GetLe<std::int64_t>(p + 12);
  c.state.mirror = {GetFloat(p + 20), GetFloat(p + 24)};
  c.state.focus = GetFloat(p + 28);
  c.rate.mirror = {GetFloat(p + 32), GetFloat(p + 36)};
  c.rate.focus = GetFloat(p + 40);
  for (double v : {c.state.mirror[0], c.state.mirror[1], c.state.focus, c.rate.mirror[0],
                   c.rate.mirror[1], c.rate.focus})
    if (!std::isfinite(v)) return GcsLinkError::kBadValue;
  out = c;
  return GcsLinkError::kNone;
}

bool GcsSequenceCheck::Accept(std::uint32_t sequence) {
  if (started_) {
    // Serial-number arithmetic: newer when less than half the range ahead.
    const auto ahead = static_cast<std::int32_t>(sequence - last_);
    if (ahead <= 0) {
      if (++stale_in_a_row_ < kResyncAfter) {
        ++stale_;
        return false;
      }
      ++resyncs_;  // a new stream (the sender restarted): taken from here
    } else {
      lost_ += static_cast<std::uint32_t>(ahead) - 1;
    }
  }
  stale_in_a_row_ = 0;
  started_ = true;
  last_ = sequence;
  ++accepted_;
  return true;
}

GcsCommandSender::GcsCommandSender(const std::string& address, std::uint16_t port) {
  const sockaddr_in to = ParseAddress(address, port, "GCS command sender");
  socket_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (socket_ < 0) throw SocketError("GCS command sender: socket for", address, port);
  if (::connect(socket_, reinterpret_cast<const sockaddr*>(&to), sizeof(to)) != 0) {
    const std::system_error error = SocketError("GCS command sender: connect to", address, port);
    ::close(socket_);
    throw error;
  }
}

GcsCommandSender::~GcsCommandSender() {
  if (socket_ >= 0) ::close(socket_);
}

bool GcsCommandSender::Send(const GazeCommand& command, std::uint8_t unit, std::int64_t sent_ns) {
  std::array<std::uint8_t, kGcsCommandBytes> bytes;
  EncodeGcsCommand(ToDatagram(command, unit, sequence_++, sent_ns), bytes);
  // Full buffers (EAGAIN, ENOBUFS) and a unit not listening (ECONNREFUSED from an earlier
  // datagram's ICMP) lose this command; the next one supersedes it.
  if (::send(socket_, bytes.data(), bytes.size(), MSG_DONTWAIT) !=
      static_cast<ssize_t>(bytes.size())) {
    ++dropped_;
    return false;
  }
  ++sent_;
  return true;
}

GcsCommandReceiver::GcsCommandReceiver(const std::string& address, std::uint16_t port,
                                       std::uint8_t unit)
    : unit_(unit) {
  const sockaddr_in at = ParseAddress(address, port, "GCS command receiver");
  socket_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (socket_ < 0) throw SocketError("GCS command receiver: socket for", address, port);
  sockaddr_in bound{};
  socklen_t length = sizeof(bound);
  if (::bind(socket_, reinterpret_cast<const sockaddr*>(&at), sizeof(at)) != 0 ||
      ::getsockname(socket_, reinterpret_cast<sockaddr*>(&bound), &length) != 0) {
    const std::system_error error = SocketError("GCS command receiver: bind", address, port);
    ::close(socket_);
    throw error;
  }
  port_ = ntohs(bound.sin_port);
}

GcsCommandReceiver::~GcsCommandReceiver() {
  if (socket_ >= 0) ::close(socket_);
}

bool GcsCommandReceiver::Wait(int timeout_ms) const {
  pollfd fd{socket_, POLLIN, 0};
  return ::poll(&fd, 1, timeout_ms) > 0 && (fd.revents & POLLIN) != 0;
}

bool GcsCommandReceiver::ReceiveOne(GcsCommandDatagram& out) {
  for (;;) {
    // MSG_TRUNC: the datagram's real length, so an oversized one is refused, not cut to fit.
    const ssize_t n = ::recv(socket_, buffer_.data(), buffer_.size(), MSG_DONTWAIT | MSG_TRUNC);
    if (n < 0) return false;  // nothing waiting (or an error: the next call tries again)
    const std::size_t length = std::min(static_cast<std::size_t>(n), buffer_.size());
    const GcsLinkError error = static_cast<std::size_t>(n) > buffer_.size()
                                   ? GcsLinkError::kBadLength
                                   : DecodeGcsCommand(std::span(buffer_.data(), length), out);
    if (error != GcsLinkError::kNone) {
      ++errors_[static_cast<int>(error)];
      continue;
    }
    if (out.unit != unit_) {
      ++wrong_unit_;
      continue;
    }
    if (sequence_.Accept(out.sequence)) return true;
  }
}

}  // namespace ace::spin
