// The CAN transport interface every CAN user of the daemon (the CiA 402 master, the emergency-
// stop input) talks through, with two implementations: SocketCAN on a kernel interface
// (socket_can_bus.hpp) and an in-process bus for tests and sim mode (in_process_can_bus.hpp).
// All calls are non-blocking and return a status instead of throwing, so the 1 kHz CAN thread
// can call them (ros2_control's rule: faults are return values, not exceptions).
#pragma once

#include <cstdint>
#include <string_view>

#include "ace/io/can_frame.hpp"

namespace ace::io {

enum class CanStatus {
  kOk,
  kEmpty,         // Read: no frame waiting
  kQueueFull,     // Write: the transmit queue is full (SocketCAN's ENOBUFS): a fault, counted
  kBusOff,        // the controller is bus-off: nothing is sent until it recovers
  kDown,          // the interface is down (ENETDOWN)
  kInvalidFrame,  // Write: the frame's id or length is not valid for the bus
  kError,         // any other failure of the transport, counted
};

const char* ToString(CanStatus status);

// ISO 11898-1 fault confinement as the controller reports it.
enum class CanBusState { kErrorActive, kErrorWarning, kErrorPassive, kBusOff };

const char* ToString(CanBusState state);

struct CanBusCounters {
  std::uint64_t tx_frames = 0;
  std::uint64_t rx_frames = 0;
  std::uint64_t tx_queue_full = 0;  // writes refused with kQueueFull
  std::uint64_t tx_errors = 0;      // writes refused for another reason
  std::uint64_t rx_errors = 0;  // failed reads, malformed frames, cut ancillary data (MSG_CTRUNC)
  std::uint64_t rx_overflows = 0;          // frames the receive queue dropped (kernel: SO_RXQ_OVFL)
  std::uint64_t error_frames = 0;          // error reports from the controller
  std::uint64_t controller_overflows = 0;  // of them, its RX or TX buffer overflowed
  std::uint64_t bus_off_events = 0;        // transitions into bus-off
  std::uint64_t restarts = 0;              // recoveries from bus-off
};

// Another user of a bus's frames, behind the bus's CiA 402 master (which reads every frame): the
// master hands it the frames it wants instead of counting them as unexpected. Called on the CAN
// thread; must not block or allocate.
class CanFrameListener {
 public:
  virtual ~CanFrameListener() = default;
  virtual bool Wants(const CanFrame& frame) const = 0;
  virtual void OnFrame(const CanFrame& frame) = 0;
};

class CanBus {
 public:
  virtual ~CanBus() = default;

  // Queues the frame for transmission. Never blocks.
  virtual CanStatus Write(const CanFrame& frame) = 0;

  // Takes the next received frame into `out` (kOk) or reports kEmpty. Error reports of the
  // controller are consumed here, update state() and the counters, and are not returned as
  // frames. Never blocks.
  virtual CanStatus Read(CanFrame& out) = 0;

  virtual CanBusState state() const = 0;
  virtual const CanBusCounters& counters() const = 0;
  virtual std::string_view name() const = 0;
};

}  // namespace ace::io
