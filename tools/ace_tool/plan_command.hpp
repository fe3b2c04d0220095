// `ace-tool plan`: one policy step of the controller (control/step_planner.hpp) on a JSON request
// from stdin, {"joints": [{"q", "qd", "qdd"} per joint], "action": [2 N numbers], optional
// "reset": [N positions]}, printed as JSON lines: a summary (status, mapped targets, braking pole,
// the collision check, the reset's configuration and duration), the T setpoints at 1 kHz, then
// the plan's reset from its terminal state until every joint is at rest at the reset
// configuration, by default the ready pose of `sim.robot` (docs/control.md, "ace-tool plan").
// The collision check uses the robot files of `sim.robot` and `margin` [m].
#pragma once

#include <iosfwd>

#include "ace/app/config.hpp"

namespace ace::tool {

// Exit status 0 when the plan is accepted, 1 when the planner refuses it (the summary's status
// says why); a malformed request throws InputError naming the field.
int RunPlan(const app::AceConfig& config, double margin, std::istream& in, std::ostream& out);

}  // namespace ace::tool
