#include "ace/io/cia402.hpp"

namespace ace::io::cia402 {
namespace {

// Controlword commands by their bit patterns (CiA 402 table "device control commands").
bool IsDisableVoltage(std::uint16_t cw) {
  return (cw & 0x0002) == 0;
}
bool IsQuickStop(std::uint16_t cw) {
  return (cw & 0x0006) == 0x0002;
}
bool IsShutdown(std::uint16_t cw) {
  return (cw & 0x0007) == 0x0006;
}
bool IsSwitchOn(std::uint16_t cw) {
  return (cw & 0x000F) == 0x0007;
}
bool IsEnableOperation(std::uint16_t cw) {
  return (cw & 0x000F) == 0x000F;
}

}  // namespace

const char* ToString(State state) {
  switch (state) {
    case State::kNotReadyToSwitchOn:
      return "not ready to switch on";
    case State::kSwitchOnDisabled:
      return "switch on disabled";
    case State::kReadyToSwitchOn:
      return "ready to switch on";
    case State::kSwitchedOn:
      return "switched on";
    case State::kOperationEnabled:
      return "operation enabled";
    case State::kQuickStopActive:
      return "quick stop active";
    case State::kFaultReactionActive:
      return "fault reaction active";
    case State::kFault:
      return "fault";
  }
  return "?";
}

State DecodeStatusword(std::uint16_t sw) {
  switch (sw & 0x004F) {
    case 0x0000:
      return State::kNotReadyToSwitchOn;
    case 0x0040:
      return State::kSwitchOnDisabled;
    case 0x000F:
      return State::kFaultReactionActive;
    case 0x0008:
      return State::kFault;
    default:
      break;
  }
  switch (sw & 0x006F) {
    case 0x0021:
      return State::kReadyToSwitchOn;
    case 0x0023:
      return State::kSwitchedOn;
    case 0x0027:
      return State::kOperationEnabled;
    case 0x0007:
      return State::kQuickStopActive;
    default:
      // Patterns the profile does not define: treat as not ready rather than guess.
      return State::kNotReadyToSwitchOn;
  }
}

std::uint16_t StatuswordBits(State state) {
  switch (state) {
    case State::kNotReadyToSwitchOn:
      return 0x0000;
    case State::kSwitchOnDisabled:
      return 0x0040;
    case State::kReadyToSwitchOn:
      return 0x0021;
    case State::kSwitchedOn:
      return 0x0023;
    case State::kOperationEnabled:
      return 0x0027;
    case State::kQuickStopActive:
      return 0x0007;
    case State::kFaultReactionActive:
      return 0x000F;
    case State::kFault:
      return 0x0008;
  }
  return 0;
}

std::uint16_t ControlwordToward(State state, bool enable) {
  if (!enable) return kCwDisableVoltage;
  switch (state) {
    case State::kSwitchOnDisabled:
      return kCwShutdown;
    case State::kReadyToSwitchOn:
      return kCwSwitchOn;
    case State::kSwitchedOn:
    case State::kOperationEnabled:
      return kCwEnableOperation;
    case State::kFault:
      return kCwFaultReset;
    case State::kNotReadyToSwitchOn:
    case State::kQuickStopActive:
    case State::kFaultReactionActive:
      return kCwDisableVoltage;
  }
  return kCwDisableVoltage;
}

State NextState(State state, std::uint16_t cw, bool fault_reset_edge) {
  switch (state) {
    case State::kFault:
      return fault_reset_edge ? State::kSwitchOnDisabled : State::kFault;  // 15
    case State::kSwitchOnDisabled:
      return IsShutdown(cw) && !IsDisableVoltage(cw) ? State::kReadyToSwitchOn : state;  // 2
    case State::kReadyToSwitchOn:
      if (IsDisableVoltage(cw) || IsQuickStop(cw)) return State::kSwitchOnDisabled;  // 7
      if (IsSwitchOn(cw) || IsEnableOperation(cw)) return State::kSwitchedOn;        // 3
      return state;
    case State::kSwitchedOn:
      if (IsDisableVoltage(cw) || IsQuickStop(cw)) return State::kSwitchOnDisabled;  // 10
      if (IsShutdown(cw)) return State::kReadyToSwitchOn;                            // 6
      if (IsEnableOperation(cw)) return State::kOperationEnabled;                    // 4
      return state;
    case State::kOperationEnabled:
      if (IsDisableVoltage(cw)) return State::kSwitchOnDisabled;  // 9
      if (IsQuickStop(cw)) return State::kQuickStopActive;        // 11
      if (IsShutdown(cw)) return State::kReadyToSwitchOn;         // 8
      if (IsSwitchOn(cw)) return State::kSwitchedOn;              // 5
      return state;
    case State::kQuickStopActive:
      return IsDisableVoltage(cw) ? State::kSwitchOnDisabled : state;  // 12
    case State::kNotReadyToSwitchOn:
    case State::kFaultReactionActive:
      return state;  // left by the drive itself (transitions 1 and 14)
  }
  return state;
}

}  // namespace ace::io::cia402
