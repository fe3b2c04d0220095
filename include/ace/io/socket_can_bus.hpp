// The CanBus on a Linux SocketCAN interface (can0, vcan0, ...): one raw CAN socket, optionally
// with CAN FD frames, non-blocking. Error frames are subscribed to (CAN_RAW_ERR_FILTER) and
// turned into the bus state and counters; a full transmit queue (ENOBUFS) is reported as a
// fault, never waited out. Receive stamps are the kernel's (SO_TIMESTAMPING, moved from
// CLOCK_REALTIME to CLOCK_MONOTONIC at read time) and the controller's raw hardware stamp where
// the driver gives one. docs/can.md has the recovery policy and the test set-up.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "ace/io/can_bus.hpp"

namespace ace::io {

// A receive filter: a frame passes when (frame id & mask) == (id & mask) (SocketCAN's
// can_filter; the masks include the extended-frame flag so 11- and 29-bit ids stay apart).
struct CanFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
  bool extended = false;
};

struct SocketCanOptions {
  std::string interface = "can0";
  bool fd = false;                 // CAN FD frames (the interface's MTU must be CANFD_MTU)
  std::vector<CanFilter> filters;  // empty = every frame
  int receive_buffer_bytes = 0;    // SO_RCVBUF; 0 = the kernel's default
};

// Whether this kernel can make raw CAN sockets at all (false where CAN is not compiled in or
// its modules are not loaded: socket(PF_CAN) fails with EAFNOSUPPORT).
bool SocketCanAvailable();

class SocketCanBus final : public CanBus {
 public:
  // Opens and binds the socket. Throws std::runtime_error naming the interface, the failing
  // call, errno's text and the likely cause (no CAN in the kernel, no such interface, no FD).
  explicit SocketCanBus(SocketCanOptions options);
  ~SocketCanBus() override;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  CanStatus Write(const CanFrame& frame) override;
  CanStatus Read(CanFrame& out) override;
  CanBusState state() const override { return state_; }
  const CanBusCounters& counters() const override { return counters_; }
  std::string_view name() const override { return options_.interface; }

  int fd() const { return socket_; }  // for poll() in a non-real-time reader

 private:
  void HandleErrorFrame(std::uint32_t can_id, const std::uint8_t* data);

  SocketCanOptions options_;
  int socket_ = -1;
  CanBusState state_ = CanBusState::kErrorActive;
  CanBusCounters counters_;
  std::uint32_t kernel_drops_ = 0;  // the last SO_RXQ_OVFL count seen
};

}  // namespace ace::io
