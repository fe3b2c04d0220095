// `ace-tool dds echo TOPIC` (samples as JSON lines, like `ros2 topic echo`) and
// `ace-tool dds send-command KIND` (one command to ace-controller, and its answer).
#pragma once

#include <iosfwd>
#include <string>

namespace ace::tool {

// Prints up to `count` samples (0 = until `timeout_s` passes without one) of a daemon topic:
// /robot/state, /diagnostics/can, /perception/ball_state or /command/result, to `out`; tells
// `log` once when the first writer is matched. Returns 0, 1 if none came within the timeout, 2
// for an unknown topic.
int RunDdsEcho(int domain, const std::string& topic, int count, double timeout_s, std::ostream& out,
               std::ostream& log);

// Sends `kind` (arm, disarm, stop, select-policy, serve) and prints the daemon's answer as JSON.
// Returns 0 when accepted, 1 when refused or unanswered within `timeout_s`, 2 for an unknown
// kind.
int RunDdsSendCommand(int domain, const std::string& kind, const std::string& policy,
                      double timeout_s, std::ostream& out);

}  // namespace ace::tool
