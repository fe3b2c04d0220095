#include "ace/core/realtime.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <alloca.h>

#include <cerrno>
#include <cstring>

namespace ace::core {
namespace {

RealtimeResult Failure(const std::string& what, int error, const char* hint) {
  RealtimeResult result;
  result.ok = false;
  result.message = what + ": " + std::strerror(error);
  if (hint != nullptr) result.message += std::string(" (") + hint + ")";
  return result;
}

}  // namespace

RealtimeResult LockMemory() {
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    const int error = errno;
    return Failure("mlockall(MCL_CURRENT | MCL_FUTURE)", error,
                   "needs CAP_IPC_LOCK or a large enough RLIMIT_MEMLOCK (LimitMEMLOCK=infinity)");
  }
  return {};
}

RealtimeResult SetCurrentThreadPriority(int priority) {
  if (priority < 0 || priority > 99) {
    return {false, "SCHED_FIFO priority " + std::to_string(priority) + " is outside 0..99"};
  }
  sched_param param{};
  param.sched_priority = priority;
  const int policy = priority == 0 ? SCHED_OTHER : SCHED_FIFO;
  const int error = pthread_setschedparam(pthread_self(), policy, &param);
  if (error != 0) {
    return Failure("pthread_setschedparam(SCHED_FIFO, " + std::to_string(priority) + ")", error,
                   "needs CAP_SYS_NICE or RLIMIT_RTPRIO >= the priority (LimitRTPRIO)");
  }
  return {};
}

RealtimeResult PinCurrentThread(std::span<const int> cpus) {
  if (cpus.empty()) return {};
  cpu_set_t set;
  CPU_ZERO(&set);
  std::string list;
  for (const int cpu : cpus) {
    if (cpu < 0 || cpu >= CPU_SETSIZE) {
      return {false,
              "CPU " + std::to_string(cpu) + " is outside 0.." + std::to_string(CPU_SETSIZE - 1)};
    }
    CPU_SET(cpu, &set);
    list += (list.empty() ? "" : ",") + std::to_string(cpu);
  }
  const int error = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
  if (error != 0) {
    return Failure("pthread_setaffinity_np(" + list + ")", error, nullptr);
  }
  return {};
}

void PrefaultStack(std::size_t bytes) {
  // Stack memory below this frame, written through volatile so that the stores stay.
  auto* stack = static_cast<volatile unsigned char*>(alloca(bytes));
  for (std::size_t i = 0; i < bytes; i += 4096)
    stack[i] = 0;
}

void NameCurrentThread(const std::string& name) {
  pthread_setname_np(pthread_self(), name.substr(0, 15).c_str());
}

}  // namespace ace::core
