// The link to the gaze-control units' actuators (issue 5, deliverable 3): one UDP datagram per
// command with a sequence number, the send time, the two mirror angles, the focus and their
// rates, and a CRC-32; the receiver's rules for damaged, stale and missing commands; and the
// sockets of both ends. The byte layout and the rules are in docs/protocols.md ("GCS command").
// Encoding, decoding and sending do not allocate (the gcs thread's path).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "ace/spin/gaze.hpp"

namespace ace::spin {

inline constexpr std::size_t kGcsCommandBytes = 48;

struct GcsCommandDatagram {
  std::uint8_t unit = 0;  // the unit's index in the gcs.units section
  std::uint32_t sequence = 0;
  std::int64_t sent_ns = 0;  // process clock
  bool tracking = false;
  bool within_limits = true;
  GcsState state;  // sent as float32
  GcsState rate;
};

enum class GcsLinkError : int {
  kNone = 0,
  kBadLength,           // not 48 bytes
  kBadMagic,            // not "AGCS"
  kUnsupportedVersion,  // not version 1
  kBadCrc,              // the CRC-32 over bytes 0..43 differs
  kBadValue,            // a value not finite, or reserved flag bits set
};
inline constexpr int kGcsLinkErrorCount = 6;
const char* ToString(GcsLinkError error);

// The datagram of a controller's command for `unit`, and back (its time from sent_ns).
GcsCommandDatagram ToDatagram(const GazeCommand& command, std::uint8_t unit, std::uint32_t sequence,
                              std::int64_t sent_ns);
GazeCommand ToCommand(const GcsCommandDatagram& datagram);

void EncodeGcsCommand(const GcsCommandDatagram& command,
                      std::span<std::uint8_t, kGcsCommandBytes> out);
// Decodes into `out`, written only on success.
GcsLinkError DecodeGcsCommand(std::span<const std::uint8_t> datagram, GcsCommandDatagram& out);

// The receiving unit's rule for sequence numbers (serial-number arithmetic, so the 32-bit counter
// may wrap): a command is taken only if it is newer than the last taken; older or repeated ones
// are counted and dropped; a gap counts its missing numbers as lost. A restarted controller
// counts from 0 again: kResyncAfter commands in a row that look stale are a new stream (the first
// two are counted stale and dropped, the third is taken and counted as a resync), so a restart
// costs two commands, not the old stream's length.
class GcsSequenceCheck {
 public:
  static constexpr int kResyncAfter = 3;

  bool Accept(std::uint32_t sequence);

  std::uint64_t accepted() const { return accepted_; }
  std::uint64_t stale() const { return stale_; }  // older than or equal to the last taken
  std::uint64_t lost() const { return lost_; }    // numbers skipped
  std::uint64_t resyncs() const { return resyncs_; }

 private:
  bool started_ = false;
  std::uint32_t last_ = 0;
  int stale_in_a_row_ = 0;
  std::uint64_t accepted_ = 0;
  std::uint64_t stale_ = 0;
  std::uint64_t lost_ = 0;
  std::uint64_t resyncs_ = 0;
};

// The controller's end: one connected, non-blocking UDP socket per unit. A full socket buffer
// drops the command (counted): the next one supersedes it anyway.
class GcsCommandSender {
 public:
  // Throws std::system_error naming the address and port.
  GcsCommandSender(const std::string& address, std::uint16_t port);
  ~GcsCommandSender();
  GcsCommandSender(const GcsCommandSender&) = delete;
  GcsCommandSender& operator=(const GcsCommandSender&) = delete;

  // Sends the command with the next sequence number; false if it could not be sent.
  bool Send(const GazeCommand& command, std::uint8_t unit, std::int64_t sent_ns);

  std::uint32_t next_sequence() const { return sequence_; }
  std::uint64_t sent() const { return sent_; }
  std::uint64_t dropped() const { return dropped_; }

 private:
  int socket_ = -1;
  std::uint32_t sequence_ = 0;
  std::uint64_t sent_ = 0;
  std::uint64_t dropped_ = 0;
};

// A unit's end (the simulated units in sim mode, tests): a bound UDP socket, read without
// blocking; every datagram decoded, checked and sequenced, the errors counted by kind.
class GcsCommandReceiver {
 public:
  // Binds address:port (port 0: any free port, see port()) for unit `unit`: datagrams addressed
  // to another unit are refused (a swapped port in a configuration). Throws std::system_error.
  GcsCommandReceiver(const std::string& address, std::uint16_t port, std::uint8_t unit);
  ~GcsCommandReceiver();
  GcsCommandReceiver(const GcsCommandReceiver&) = delete;
  GcsCommandReceiver& operator=(const GcsCommandReceiver&) = delete;

  // Reads every waiting datagram; calls on_command(const GcsCommandDatagram&) for each one taken,
  // in arrival order. Returns how many were taken.
  template <class OnCommand>
  int Receive(OnCommand&& on_command) {
    int taken = 0;
    GcsCommandDatagram command;
    while (ReceiveOne(command)) {
      on_command(command);
      ++taken;
    }
    return taken;
  }

  // Waits up to timeout_ms for a datagram (poll); true if one is waiting.
  bool Wait(int timeout_ms) const;

  std::uint16_t port() const { return port_; }
  const GcsSequenceCheck& sequence() const { return sequence_; }
  std::uint64_t errors(GcsLinkError error) const { return errors_[static_cast<int>(error)]; }
  std::uint64_t wrong_unit() const { return wrong_unit_; }

 private:
  // The next datagram taken (skipping and counting refused ones); false when none is waiting.
  bool ReceiveOne(GcsCommandDatagram& out);

  int socket_ = -1;
  std::uint16_t port_ = 0;
  std::uint8_t unit_ = 0;
  std::uint64_t wrong_unit_ = 0;
  GcsSequenceCheck sequence_;
  std::array<std::uint64_t, kGcsLinkErrorCount> errors_{};
  std::array<std::uint8_t, 512> buffer_{};
};

}  // namespace ace::spin
