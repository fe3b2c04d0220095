// The cameras' mask datagrams off the network (issue 4, deliverable 4): one non-blocking UDP
// socket per configured port, read in batches with recvmmsg into buffers allocated once, every
// datagram handed to the frame assembler. Oversized datagrams (cut by the kernel) and socket
// errors are counted, never fatal. The caller gives the arrival time from its clock (the
// receiver reads none), so a recorded session replays through the same code.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include <sys/socket.h>

#include "ace/perception/frame_assembler.hpp"

namespace ace::perception {

struct MaskReceiverSettings {
  std::string address = "0.0.0.0";   // the IPv4 address to bind
  std::vector<std::uint16_t> ports;  // 0: any free port (tests)
  std::size_t batch = 64;            // datagrams per recvmmsg call
  std::size_t max_datagram = 9000;  // bytes; larger ones are counted and dropped (jumbo frames fit)
  int receive_buffer_bytes = 4 << 20;  // SO_RCVBUF asked for (the kernel may grant less)
  // recvmmsg calls per socket and Receive: a flooding sender cannot keep Receive from
  // returning (to the deadlines and the other sockets).
  std::size_t max_batches = 16;
};

struct MaskReceiverCounts {
  std::uint64_t datagrams = 0;  // handed to the assembler
  std::uint64_t oversized = 0;  // longer than max_datagram
  std::uint64_t errors = 0;     // recvmmsg failures other than "nothing waiting"
  int last_errno = 0;
};

// Sees every datagram the receiver hands to the assembler, just before it does (the controller
// records a live session's datagrams with it, so that the session replays).
using DatagramTap =
    std::function<void(std::span<const std::uint8_t> datagram, std::int64_t now_ns)>;

class MaskReceiver {
 public:
  // Opens and binds every port. Throws std::system_error naming the address and port.
  explicit MaskReceiver(const MaskReceiverSettings& settings);
  ~MaskReceiver();
  MaskReceiver(const MaskReceiver&) = delete;
  MaskReceiver& operator=(const MaskReceiver&) = delete;

  // The bound ports, in the settings' order (the kernel's choice where 0 was asked).
  const std::vector<std::uint16_t>& ports() const { return bound_ports_; }

  // Waits up to `timeout_ms` (0: not at all, -1: forever) for a datagram on any socket (poll);
  // true if one is waiting. EINTR counts as a wake-up without data.
  bool Wait(int timeout_ms);

  // Reads every datagram waiting on every socket into the assembler, as arrived at `now_ns`, each
  // shown to `tap` first if one is given. Returns how many were handed on. Does not block or
  // allocate (nor may the tap).
  std::size_t Receive(std::int64_t now_ns, FrameAssembler& assembler,
                      const DatagramTap* tap = nullptr);

  const MaskReceiverCounts& counts() const { return counts_; }

 private:
  MaskReceiverSettings settings_;
  std::vector<int> sockets_;
  std::vector<std::uint16_t> bound_ports_;
  std::vector<std::uint8_t> buffers_;  // batch x (max_datagram + 1)
  std::vector<::iovec> iovecs_;
  std::vector<::mmsghdr> messages_;
  MaskReceiverCounts counts_;
};

}  // namespace ace::perception
