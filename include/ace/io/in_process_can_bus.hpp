// A CAN bus inside the process, for tests and sim mode: the daemon's CiA 402 master and the
// simulated drives exchange the same frames as over SocketCAN, with the bus's timing. A frame
// written at time t joins its node's transmit queue; the bus sends one frame at a time, the
// lowest identifier among the queue heads winning arbitration whenever the bus goes idle (as
// on a real bus), each frame taking its worst-case stuffed length at the configured bit rates;
// every other node receives it, stamped with the time its transmission ended, once the clock
// has reached that time.
//
// Deterministic and single-threaded: all nodes of one bus are used from one thread (sim mode
// steps the master and the simulated drives in the same CAN cycle). Memory is fixed at
// construction; Write, Read and Pump never allocate.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "ace/core/clock.hpp"
#include "ace/io/can_bus.hpp"

namespace ace::io {

struct InProcessCanBusOptions {
  std::string name = "sim-can0";
  CanBitRates rates;
  bool fd = false;                    // whether CAN FD frames are allowed
  std::size_t tx_queue_frames = 32;   // per node, like a txqueuelen: beyond it kQueueFull
  std::size_t rx_queue_frames = 256;  // per node, beyond it the oldest is kept, the new dropped
};

class InProcessCanNetwork;

// One node's view of the bus: what it writes, every other node receives.
class InProcessCanNode final : public CanBus {
 public:
  CanStatus Write(const CanFrame& frame) override;
  CanStatus Read(CanFrame& out) override;
  CanBusState state() const override;
  const CanBusCounters& counters() const override { return counters_; }
  std::string_view name() const override;

 private:
  friend class InProcessCanNetwork;
  InProcessCanNode(InProcessCanNetwork& network, std::size_t index,
                   const InProcessCanBusOptions& options);

  struct Queued {
    CanFrame frame;
    std::int64_t time_ns = 0;  // enqueue time (tx) or end of transmission (rx)
  };
  // Fixed-capacity FIFO of frames.
  struct Ring {
    std::vector<Queued> slots;
    std::size_t head = 0;
    std::size_t size = 0;
    bool Push(const Queued& q);
    const Queued& Front() const { return slots[head]; }
    void Pop();
  };

  InProcessCanNetwork* network_;
  std::size_t index_;
  Ring tx_;
  Ring rx_;
  CanBusCounters counters_;
};

// The bus itself: owns the nodes and delivers their frames as the clock moves.
class InProcessCanNetwork {
 public:
  // Throws std::invalid_argument for a non-positive bit rate or empty queues.
  InProcessCanNetwork(core::Clock& clock, InProcessCanBusOptions options);

  // A new node on this bus; the network keeps ownership (nodes live as long as it does).
  InProcessCanNode& AddNode();

  // Sends what the bus would have sent by now. Read() and Write() call it; a test can too.
  void Pump();

  // By when the frames queued now will all have been sent: an upper bound (worst-case lengths,
  // the frame on the bus counted in full).
  std::int64_t IdleAtNs() const;

  // Takes the bus out of service (every node sees kBusOff) or brings it back, for tests and
  // the simulator's fault injection.
  void SetBusOff(bool bus_off);
  bool bus_off() const { return bus_off_; }

  // Fraction of time the bus was busy since construction (0..1).
  double Load() const;
  const InProcessCanBusOptions& options() const { return options_; }

 private:
  friend class InProcessCanNode;

  core::Clock* clock_;
  InProcessCanBusOptions options_;
  std::vector<std::unique_ptr<InProcessCanNode>> nodes_;
  std::int64_t start_ns_;
  std::int64_t bus_free_ns_;  // when the frame on the bus (if any) ends
  std::int64_t busy_ns_ = 0;
  bool bus_off_ = false;
};

}  // namespace ace::io
