// The few real-time set-up steps of a thread, as named helpers (ros2_control's realtime_tools
// does the same): lock memory, SCHED_FIFO at a priority, pin to CPUs, pre-fault the stack. Each
// returns what went wrong instead of throwing, because a process without real-time privileges
// (a laptop, CI) must start anyway with one clear warning.
#pragma once

#include <span>
#include <string>

namespace ace::core {

struct RealtimeResult {
  bool ok = true;
  std::string message;  // why not, when !ok: the call, errno's text and the likely cause
};

// mlockall(MCL_CURRENT | MCL_FUTURE): no page of the process is ever paged out.
RealtimeResult LockMemory();

// SCHED_FIFO at `priority` (1..99) for the calling thread; priority 0 means SCHED_OTHER.
RealtimeResult SetCurrentThreadPriority(int priority);

// Restricts the calling thread to `cpus` (an empty list leaves the affinity as it is).
RealtimeResult PinCurrentThread(std::span<const int> cpus);

// Touches `bytes` of stack so that the pages are mapped (and locked, after LockMemory) before
// the loop starts, rather than faulted in on the first deep call.
void PrefaultStack(std::size_t bytes);

// Names the calling thread (at most 15 characters are kept; shown by top -H and gdb).
void NameCurrentThread(const std::string& name);

}  // namespace ace::core
