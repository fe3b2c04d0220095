// A simulated safety controller for sim mode and tests: on a CAN bus node it sends the
// emergency-stop input's run-permit frame (io/estop_input.hpp) every period; pressing its stop
// button makes it send stop frames instead, and a silent one (a broken wire) sends nothing.
#pragma once

#include <cstdint>

#include "ace/core/clock.hpp"
#include "ace/io/can_bus.hpp"
#include "ace/io/estop_input.hpp"

namespace ace::sim {

class SimulatedSafetyController {
 public:
  SimulatedSafetyController(io::CanBus& bus, core::Clock& clock, std::uint32_t id,
                            std::int64_t period_ns)
      : bus_(&bus), clock_(&clock), id_(id), period_ns_(period_ns) {}

  // Sends the frame when it is due. Call at least once per period.
  void Poll() {
    const std::int64_t now = clock_->NowNs();
    if (silent_ || now < next_ns_) return;
    io::CanFrame f;
    f.id = id_;
    f.len = 1;
    f.data[0] = pressed_ ? 0x00 : io::kEstopRunPermitted;
    bus_->Write(f);  // a refused write is silence, which the input treats as a stop
    next_ns_ = now + period_ns_;
  }
  void PressStop(bool pressed) {
    pressed_ = pressed;
    next_ns_ = 0;  // a change goes out at the next poll
  }
  void SetSilent(bool silent) { silent_ = silent; }

 private:
  io::CanBus* bus_;
  core::Clock* clock_;
  std::uint32_t id_;
  std::int64_t period_ns_;
  std::int64_t next_ns_ = 0;
  bool pressed_ = false;
  bool silent_ = false;
};

}  // namespace ace::sim
