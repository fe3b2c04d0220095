// The CiA 402 drive profile as far as cyclic synchronous position mode needs it: the objects,
// the power drive system's state machine read from the statusword, and the controlword that
// moves a drive one step toward operation enabled (or out of a fault). Shared by the master and
// the simulated drive, so both read the state machine the same way.
#pragma once

#include <cstdint>

namespace ace::io::cia402 {

inline constexpr std::uint16_t kControlword = 0x6040;
inline constexpr std::uint16_t kStatusword = 0x6041;
inline constexpr std::uint16_t kModesOfOperation = 0x6060;
inline constexpr std::uint16_t kModesOfOperationDisplay = 0x6061;
inline constexpr std::uint16_t kPositionActual = 0x6064;
inline constexpr std::uint16_t kVelocityActual = 0x606C;
inline constexpr std::uint16_t kTargetPosition = 0x607A;
inline constexpr std::uint16_t kVelocityOffset = 0x60B1;
inline constexpr std::uint16_t kInterpolationTimePeriod = 0x60C2;  // sub 1 value, sub 2 10^x s
// What the drive does when its connection is lost (a heartbeat consumer timeout, bus-off): i16,
// 0 nothing, 1 fault, 2 disable voltage, 3 quick stop (CiA 402).
inline constexpr std::uint16_t kAbortConnectionOption = 0x6007;
inline constexpr std::int16_t kAbortConnectionQuickStop = 3;
inline constexpr std::int8_t kCyclicSynchronousPosition = 8;

// The states of CiA 402's power drive system state machine (figure "state machine").
enum class State {
  kNotReadyToSwitchOn,
  kSwitchOnDisabled,
  kReadyToSwitchOn,
  kSwitchedOn,
  kOperationEnabled,
  kQuickStopActive,
  kFaultReactionActive,
  kFault,
};

const char* ToString(State state);

// Statusword bits 0-3, 5 and 6 decide the state.
State DecodeStatusword(std::uint16_t statusword);
// The statusword bits a drive in `state` reports (the other bits 0).
std::uint16_t StatuswordBits(State state);

// Controlword commands (bits 0-3 and 7).
inline constexpr std::uint16_t kCwShutdown = 0x0006;
inline constexpr std::uint16_t kCwSwitchOn = 0x0007;
inline constexpr std::uint16_t kCwEnableOperation = 0x000F;
inline constexpr std::uint16_t kCwDisableVoltage = 0x0000;
inline constexpr std::uint16_t kCwQuickStop = 0x0002;
inline constexpr std::uint16_t kCwFaultReset = 0x0080;

// The controlword that moves a drive from `state` one transition toward operation enabled
// (enable) or toward switch-on disabled (!enable). In fault, enabling asks for a fault reset;
// the caller sends it with bit 7 low for a cycle first so that bit 7 rises.
std::uint16_t ControlwordToward(State state, bool enable);

// What a drive in `state` does with `controlword`: the next state (transitions 2 to 12 and 15
// of the profile; a command with no transition from `state` leaves it there).
State NextState(State state, std::uint16_t controlword, bool fault_reset_edge);

}  // namespace ace::io::cia402
