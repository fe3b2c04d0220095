// The daemon's samples as the IDL messages its log and telemetry carry (`/robot/state`,
// `/diagnostics/can`). The conversion allocates, so it runs on the recorder and telemetry
// threads, never on the CAN thread.
#pragma once

#include <CanDiagnostics.h>
#include <RobotState.h>

#include <string>
#include <vector>

#include "ace/app/can_cycle.hpp"

namespace ace::app {

msgs::RobotState ToMessage(const RobotSample& sample);
// `bus_names` in the order of CanCycle's buses.
msgs::CanDiagnostics ToMessage(const DiagnosticsSample& sample,
                               const std::vector<std::string>& bus_names);

}  // namespace ace::app
