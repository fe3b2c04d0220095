// The software emergency-stop input (docs/operations.md, "Emergency stop"): a safety controller
// on one of the CAN buses sends a run-permit frame (classic, daemon.estop.id) at least every
// daemon.estop.timeout; a first data byte of 0x01 permits motion, any other value asks for a
// stop. A stop frame, a malformed one, or silence (a broken wire, a dead safety controller) is
// an emergency stop: the input fails safe. It does not replace the hardwired emergency stop
// (the drives' safe torque off); it makes the controller stop under control and refuse to arm
// until motion is permitted again.
#pragma once

#include <cstdint>

#include "ace/io/can_bus.hpp"

namespace ace::io {

inline constexpr std::uint8_t kEstopRunPermitted = 0x01;

class EstopInput final : public CanFrameListener {
 public:
  EstopInput(std::uint32_t id, std::int64_t timeout_ns) : id_(id), timeout_ns_(timeout_ns) {}

  bool Wants(const CanFrame& frame) const override { return !frame.extended && frame.id == id_; }
  void OnFrame(const CanFrame& frame) override {
    const bool well_formed = !frame.fd && frame.len >= 1;
    if (!well_formed) ++malformed_;
    permitted_ = well_formed && frame.data[0] == kEstopRunPermitted;
    if (!permitted_) ++stop_frames_;
    last_ns_ = frame.timestamp_ns;
    seen_ = true;
  }

  // Whether the latest frame permitted motion and is at most the timeout old at `now_ns`.
  bool Permitted(std::int64_t now_ns) const {
    return seen_ && permitted_ && now_ns - last_ns_ <= timeout_ns_;
  }
  std::uint32_t id() const { return id_; }
  std::uint64_t stop_frames() const { return stop_frames_; }  // the malformed ones included
  std::uint64_t malformed() const { return malformed_; }

 private:
  std::uint32_t id_;
  std::int64_t timeout_ns_;
  bool seen_ = false;
  bool permitted_ = false;
  std::int64_t last_ns_ = 0;
  std::uint64_t stop_frames_ = 0;
  std::uint64_t malformed_ = 0;
};

}  // namespace ace::io
