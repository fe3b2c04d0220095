// The JSON front end of the step planner.
#include "plan_command.hpp"

#include <algorithm>
#include <cmath>
#include <istream>
#include <iterator>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ace/control/step_planner.hpp"
#include "json_input.hpp"

namespace ace::tool {
namespace {

nlohmann::json Samples(const std::vector<control::JointSample>& joints, double t, bool reset) {
  nlohmann::json line = {{"t", t}};
  if (reset) line["reset"] = true;
  nlohmann::json q = nlohmann::json::array(), qd = nlohmann::json::array(),
                 qdd = nlohmann::json::array();
  for (const auto& s : joints) {
    q.push_back(s.q);
    qd.push_back(s.qd);
    qdd.push_back(s.qdd);
  }
  line["q"] = q;
  line["qd"] = qd;
  line["qdd"] = qdd;
  return line;
}

}  // namespace

int RunPlan(const app::AceConfig& config, double margin, std::istream& in, std::ostream& out) {
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const nlohmann::json request = ParseJsonObject(text);
  ExpectOnlyKeys(request, {"joints", "action", "reset"}, "plan request");
  const double period = config.joint_dynamics.command_period;
  // The request is read in full before the planner is built (its collision check's tables take
  // a while), so that a malformed one fails at once.
  const auto n = static_cast<int>(config.joint_limits.size());
  if (!request.contains("joints") || !request["joints"].is_array() ||
      static_cast<int>(request["joints"].size()) != n) {
    throw InputError("plan request: joints: expected an array of " + std::to_string(n) +
                     " joint states {q, qd, qdd}, in the robot's joint order");
  }
  std::vector<control::JointSample> start;
  for (int j = 0; j < n; ++j) {
    const nlohmann::json& joint = request["joints"][static_cast<std::size_t>(j)];
    const std::string where = "plan request: joints[" + std::to_string(j) + "]";
    if (!joint.is_object()) throw InputError(where + ": expected an object {q, qd, qdd}");
    ExpectOnlyKeys(joint, {"q", "qd", "qdd"}, where);
    try {
      start.push_back({RequireNumber(joint, "q"), OptionalNumber(joint, "qd", 0.0),
                       OptionalNumber(joint, "qdd", 0.0)});
    } catch (const InputError& e) {
      throw InputError(where + ": " + e.what());
    }
  }
  if (!request.contains("action") || !request["action"].is_array() ||
      static_cast<int>(request["action"].size()) != 2 * n) {
    throw InputError("plan request: action: expected an array of " + std::to_string(2 * n) +
                     " numbers in [-1, 1] (a_q of every joint, then a_qd of every joint)");
  }
  std::vector<double> action;
  for (std::size_t i = 0; i < request["action"].size(); ++i) {
    const nlohmann::json& a = request["action"][i];
    if (!a.is_number()) {
      throw InputError("plan request: action[" + std::to_string(i) + "]: expected a number");
    }
    action.push_back(a.get<double>());
  }

  // The reset configuration: the request's, or the ready pose the simulator waits in.
  std::vector<double> reset = config.world.robot.ready;
  if (request.contains("reset")) {
    const nlohmann::json& r = request["reset"];
    if (!r.is_array() || static_cast<int>(r.size()) != n ||
        !std::all_of(r.begin(), r.end(), [](const nlohmann::json& x) { return x.is_number(); })) {
      throw InputError("plan request: reset: expected an array of " + std::to_string(n) +
                       " joint positions, in the robot's joint order");
    }
    reset = r.get<std::vector<double>>();
  }
  // The robot's collision geometry, as the simulator reads it (`sim.robot`).
  const robot::CollisionModel model(config.world.robot.urdf, config.world.robot.collision);
  control::StepPlanner planner(config.joint_limits, control::kPolicyHorizonSegments, period, model,
                               margin);
  if (!planner.SetResetConfiguration(reset)) {
    throw InputError(
        "plan request: reset: the configuration is outside the joint limits (robot.limits)");
  }

  const control::StepStatus status = planner.Plan(start, action);
  nlohmann::json summary = {
      {"status", control::ToString(status)}, {"period", period}, {"segments", planner.segments()}};
  const control::CollisionCheckResult& check = planner.collision_check();
  if (check.queries > 0) {
    summary["collision"] = {{"verdict", control::ToString(check.verdict)},
                            {"knot", check.knot},
                            {"queries", check.queries},
                            {"min_clearance", check.min_clearance},
                            {"margin", margin}};
  }
  if (status != control::StepStatus::kOk) {
    out << summary.dump() << '\n';
    return 1;
  }
  nlohmann::json targets = nlohmann::json::array();
  for (int j = 0; j < n; ++j) {
    const control::MappedTarget& t = planner.targets()[static_cast<std::size_t>(j)];
    targets.push_back({{"joint", planner.mapper(j).limits().name},
                       {"q", t.q},
                       {"qd", t.qd},
                       {"qdd_min", t.qdd.lo},
                       {"qdd_max", t.qdd.hi},
                       {"braking_pole", planner.mapper(j).braking_pole()}});
  }
  summary["targets"] = targets;
  summary["qp_iterations"] = planner.qp_iterations();
  summary["reset"] = {{"configuration", reset}, {"duration", planner.reset().duration()}};
  out << summary.dump() << '\n';
  std::vector<control::JointSample> row(static_cast<std::size_t>(n));
  for (int k = 1; k <= planner.segments(); ++k) {
    for (int j = 0; j < n; ++j)
      row[static_cast<std::size_t>(j)] = planner.setpoint(k, j);
    out << Samples(row, k * period, false).dump() << '\n';
  }
  // The reset, sampled until every joint is at rest at the configuration.
  const int reset_samples = static_cast<int>(std::ceil(planner.reset().duration() / period));
  for (int k = 1; k <= reset_samples; ++k) {
    for (int j = 0; j < n; ++j)
      row[static_cast<std::size_t>(j)] =
          planner.reset().joint(static_cast<std::size_t>(j)).At(k * period);
    out << Samples(row, (planner.segments() + k) * period, true).dump() << '\n';
  }
  return 0;
}

}  // namespace ace::tool
