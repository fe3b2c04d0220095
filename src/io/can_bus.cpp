#include "ace/io/can_bus.hpp"

namespace ace::io {

const char* ToString(CanStatus status) {
  switch (status) {
    case CanStatus::kOk:
      return "ok";
    case CanStatus::kEmpty:
      return "empty";
    case CanStatus::kQueueFull:
      return "transmit queue full";
    case CanStatus::kBusOff:
      return "bus-off";
    case CanStatus::kDown:
      return "interface down";
    case CanStatus::kInvalidFrame:
      return "invalid frame";
    case CanStatus::kError:
      return "transport error";
  }
  return "?";
}

const char* ToString(CanBusState state) {
  switch (state) {
    case CanBusState::kErrorActive:
      return "error-active";
    case CanBusState::kErrorWarning:
      return "error-warning";
    case CanBusState::kErrorPassive:
      return "error-passive";
    case CanBusState::kBusOff:
      return "bus-off";
  }
  return "?";
}

}  // namespace ace::io
