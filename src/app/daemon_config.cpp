#include "ace/app/daemon_config.hpp"

#include <arpa/inet.h>

#include <algorithm>
#include <cmath>

namespace ace::app {
namespace {

using core::ConfigError;
using core::ConfigNode;
using core::NumberRange;

ThreadConfig ParseThread(const ConfigNode& node) {
  ThreadConfig t;
  t.priority = static_cast<int>(node.Integer("priority", 0, 99));
  for (const std::int64_t cpu : node.IntegerList("cpus", 0, 1023)) {
    t.cpus.push_back(static_cast<int>(cpu));
  }
  node.ExpectNoOtherKeys();
  return t;
}

}  // namespace

DaemonConfig ParseDaemonConfig(const ConfigNode& section, const robot::JointDynamicsConfig& joints,
                               std::size_t gcs_units) {
  DaemonConfig c;
  const std::string mode = section.Choice("mode", {"live", "sim", "replay"});
  c.mode =
      mode == "live" ? DaemonMode::kLive : (mode == "sim" ? DaemonMode::kSim : DaemonMode::kReplay);
  c.lock_memory = section.Bool("lock_memory");
  c.arm_on_start = section.Bool("arm_on_start");
  c.diagnostics_period = section.Number("diagnostics_period", NumberRange::Closed(1e-3, 10), "s");

  const ConfigNode threads = section.Child("threads");
  c.can_thread = ParseThread(threads.Child("can"));
  c.supervisor_thread = ParseThread(threads.Child("supervisor"));
  c.recorder_thread = ParseThread(threads.Child("recorder"));
  c.telemetry_thread = ParseThread(threads.Child("telemetry"));
  c.perception_thread = ParseThread(threads.Child("perception"));
  c.gcs_thread = ParseThread(threads.Child("gcs"));
  c.court_thread = ParseThread(threads.Child("court"));
  threads.ExpectNoOtherKeys();

  const ConfigNode supervisor = section.Child("supervisor");
  c.supervisor_period = supervisor.Number("period", NumberRange::Closed(1e-3, 10), "s");
  c.stale_after = supervisor.Number("stale_after", NumberRange::Closed(1e-3, 60), "s");
  supervisor.ExpectNoOtherKeys();
  if (c.stale_after <= c.supervisor_period) {
    throw ConfigError(supervisor.path() + ".stale_after: expected more than period (" +
                      std::to_string(c.supervisor_period) + " s)");
  }
  const ConfigNode recorder = section.Child("recorder");
  c.recorder_queue = static_cast<std::size_t>(recorder.Integer("queue", 16, 1 << 20));
  recorder.ExpectNoOtherKeys();

  const ConfigNode perception = section.Child("perception");
  c.perception_address = perception.String("address");
  in_addr parsed{};
  if (inet_pton(AF_INET, c.perception_address.c_str(), &parsed) != 1) {
    throw ConfigError(perception.path() +
                      ".address: expected an IPv4 address such as 0.0.0.0, got '" +
                      c.perception_address + "'");
  }
  for (const std::int64_t port : perception.IntegerList("ports", 0, 65535))
    c.perception_ports.push_back(static_cast<std::uint16_t>(port));
  perception.ExpectNoOtherKeys();

  const ConfigNode court = section.Child("court");
  c.court = court.Bool("enabled");
  court.ExpectNoOtherKeys();
  if (c.court && c.mode != DaemonMode::kSim) {
    throw ConfigError(court.path() + ".enabled: the court is sim mode's (daemon.mode is " + mode +
                      ")");
  }
  if (c.court && c.perception_ports.empty()) {
    throw ConfigError(court.path() +
                      ".enabled: expected daemon.perception.ports set (the court sends the "
                      "cameras' datagrams there)");
  }

  const ConfigNode gcs = section.Child("gcs");
  c.gcs_address = gcs.String("address");
  if (inet_pton(AF_INET, c.gcs_address.c_str(), &parsed) != 1) {
    throw ConfigError(gcs.path() + ".address: expected an IPv4 address such as 127.0.0.1, got '" +
                      c.gcs_address + "'");
  }
  for (const std::int64_t port : gcs.IntegerList("ports", 1, 65535))
    c.gcs_ports.push_back(static_cast<std::uint16_t>(port));
  if (!c.gcs_ports.empty() && c.gcs_ports.size() != gcs_units) {
    throw ConfigError(gcs.path() + ".ports: expected one port per unit of gcs.units (" +
                      std::to_string(gcs_units) + "), got " + std::to_string(c.gcs_ports.size()));
  }
  gcs.ExpectNoOtherKeys();

  const ConfigNode telemetry = section.Child("telemetry");
  c.telemetry = telemetry.Bool("enabled");
  c.telemetry_domain = static_cast<int>(telemetry.Integer("domain", 0, 232));
  c.telemetry_period = telemetry.Number("period", NumberRange::Closed(1e-3, 10), "s");
  telemetry.ExpectNoOtherKeys();

  const ConfigNode can = section.Child("can");
  c.cycle = can.Number("cycle", NumberRange::Closed(1e-3, 0.255), "s");
  const double cycle_ms = c.cycle * 1e3;
  if (std::abs(cycle_ms - std::round(cycle_ms)) > 1e-9) {
    throw ConfigError(can.path() + ".cycle: expected a whole number of milliseconds (the " +
                      "CiA 402 interpolation period 60C2h is set in ms), got " +
                      std::to_string(c.cycle) + " s");
  }
  if (c.mode != DaemonMode::kLive && std::abs(c.cycle - joints.command_period) > 1e-12) {
    throw ConfigError(
        can.path() + ".cycle: expected robot.joint_dynamics.command_period (" +
        std::to_string(joints.command_period) +
        " s) in sim and replay mode: the simulated drives step their dynamics once per SYNC");
  }
  c.max_bus_load = can.Number("max_bus_load", NumberRange::Positive(1.0));
  c.boot_timeout = can.Number("boot_timeout", NumberRange::Positive(60), "s");
  c.sdo_timeout = can.Number("sdo_timeout", NumberRange::Positive(10), "s");
  c.heartbeat_ms = static_cast<int>(can.Integer("heartbeat_ms", 1, 65535));
  c.heartbeat_timeout = can.Number("heartbeat_timeout", NumberRange::Positive(60), "s");
  c.master_node = static_cast<int>(can.Integer("master_node", 0, 127));
  c.master_heartbeat_ms = static_cast<int>(can.Integer("master_heartbeat_ms", 1, 65535));
  if (c.master_node != 0 && c.master_heartbeat_ms * 1e-3 >= c.heartbeat_timeout) {
    throw ConfigError(can.path() + ".master_heartbeat_ms: expected less than heartbeat_timeout (" +
                      std::to_string(c.heartbeat_timeout) +
                      " s), the drives' consumer time for it");
  }
  if (c.heartbeat_timeout <= c.heartbeat_ms * 1e-3) {
    throw ConfigError(can.path() + ".heartbeat_timeout: expected more than heartbeat_ms (" +
                      std::to_string(c.heartbeat_ms) + " ms)");
  }
  c.max_missed_feedback = static_cast<int>(can.Integer("max_missed_feedback", 1, 1000));

  const ConfigNode buses = can.Child("buses");
  for (const std::string& name : buses.Keys()) {
    const ConfigNode b = buses.Child(name);
    CanBusConfig bus;
    bus.name = name;
    bus.interface = b.String("interface");
    bus.rates.nominal_bps = b.Number("bitrate", NumberRange::Closed(10e3, 1e6), "bit/s");
    bus.rates.data_bps = b.Number("data_bitrate", NumberRange::Closed(10e3, 10e6), "bit/s");
    bus.fd = b.Bool("fd");
    b.ExpectNoOtherKeys();
    c.buses.push_back(std::move(bus));
  }
  buses.ExpectNoOtherKeys();

  const ConfigNode drives = can.Child("drives");
  const std::vector<std::string> names = drives.Keys();
  if (names.size() != joints.joints.size()) {
    throw ConfigError(drives.path() + ": expected one drive per joint of " +
                      "robot.joint_dynamics (" + std::to_string(joints.joints.size()) + "), got " +
                      std::to_string(names.size()));
  }
  for (std::size_t j = 0; j < names.size(); ++j) {
    if (names[j] != joints.joints[j].name) {
      throw ConfigError(drives.path() + "." + names[j] + ": expected the joint " +
                        joints.joints[j].name + " here (drives in the robot's joint order)");
    }
    const ConfigNode d = drives.Child(names[j]);
    DriveConfig drive;
    drive.joint = names[j];
    const std::string bus = d.String("bus");
    bool found = false;
    for (std::size_t b = 0; b < c.buses.size(); ++b) {
      if (c.buses[b].name == bus) {
        drive.bus = b;
        found = true;
      }
    }
    if (!found) {
      throw ConfigError(d.path() + ".bus: expected one of the keys of " + buses.path() +
                        ", got \"" + bus + "\"");
    }
    drive.node = static_cast<std::uint8_t>(d.Integer("node", 1, 127));
    if (drive.node == c.master_node) {
      throw ConfigError(d.path() + ".node: " + std::to_string(drive.node) +
                        " is the master's (daemon.can.master_node)");
    }
    for (const DriveConfig& other : c.drives) {
      if (other.bus == drive.bus && other.node == drive.node) {
        throw ConfigError(d.path() + ".node: " + std::to_string(drive.node) +
                          " is already the node of " + other.joint + " on bus " + bus);
      }
    }
    drive.counts_per_unit = d.Number("counts_per_unit", NumberRange::Positive(1e9), "1/m or 1/rad");
    drive.velocity_offset = d.Bool("velocity_offset");
    d.ExpectNoOtherKeys();
    c.drives.push_back(std::move(drive));
  }
  drives.ExpectNoOtherKeys();
  can.ExpectNoOtherKeys();

  const ConfigNode estop = section.Child("estop");
  const std::string estop_bus = estop.String("bus");
  if (estop_bus != "none") {
    std::string bus_names;
    for (std::size_t b = 0; b < c.buses.size(); ++b) {
      if (c.buses[b].name == estop_bus) c.estop_bus = static_cast<int>(b);
      bus_names += ", " + c.buses[b].name;
    }
    if (c.estop_bus < 0) {
      throw ConfigError(estop.path() + ".bus: expected none" + bus_names + "; got " + estop_bus);
    }
  }
  c.estop_id = static_cast<std::uint32_t>(estop.Integer("id", 1, 0x7FF));
  c.estop_timeout = estop.Number("timeout", NumberRange::Closed(0.002, 1.0), "s");
  if (c.estop_bus >= 0) {
    if (c.estop_timeout < 5 * c.cycle) {
      throw ConfigError(estop.path() + ".timeout: expected at least 5 CAN cycles (" +
                        std::to_string(5 * c.cycle) + " s): a permit late by a cycle is no stop");
    }
    const bool has_drives =
        std::any_of(c.drives.begin(), c.drives.end(),
                    [&](const DriveConfig& d) { return static_cast<int>(d.bus) == c.estop_bus; });
    if (!has_drives) {
      throw ConfigError(estop.path() + ".bus: " + estop_bus +
                        " has no drives, so it is not opened; expected a bus with drives");
    }
    if (io::Cia402UsesIdentifier(MasterOptions(c, static_cast<std::size_t>(c.estop_bus)),
                                 c.estop_id)) {
      throw ConfigError(estop.path() + ".id: " + std::to_string(c.estop_id) +
                        " is used by the CANopen traffic of bus " + estop_bus + " (node " +
                        std::to_string(c.estop_id & 0x7F) + ")");
    }
  }
  estop.ExpectNoOtherKeys();
  section.ExpectNoOtherKeys();

  // The bus-load check at start-up, here already, so that `config check` finds it too.
  for (std::size_t b = 0; b < c.buses.size(); ++b) {
    const io::Cia402MasterOptions options = MasterOptions(c, b);
    if (options.drives.empty()) continue;
    const std::string overload = io::Cia402LoadProblem(options);
    if (!overload.empty()) {
      throw ConfigError(buses.path() + "." + c.buses[b].name + ": its " + overload +
                        " (daemon.can.max_bus_load)");
    }
  }
  return c;
}

io::Cia402MasterOptions MasterOptions(const DaemonConfig& config, std::size_t bus) {
  io::Cia402MasterOptions o;
  const CanBusConfig& b = config.buses[bus];
  o.bus_name = b.name;
  o.rates = b.rates;
  o.fd = b.fd;
  o.cycle_ns = std::llround(config.cycle * 1e9);
  o.boot_timeout_ns = std::llround(config.boot_timeout * 1e9);
  o.sdo_timeout_ns = std::llround(config.sdo_timeout * 1e9);
  o.heartbeat_ms = static_cast<std::uint16_t>(config.heartbeat_ms);
  o.heartbeat_timeout_ns = std::llround(config.heartbeat_timeout * 1e9);
  o.master_node = static_cast<std::uint8_t>(config.master_node);
  o.master_heartbeat_ms = static_cast<std::uint16_t>(config.master_heartbeat_ms);
  o.max_missed_feedback = config.max_missed_feedback;
  o.max_bus_load = config.max_bus_load;
  for (const DriveConfig& d : config.drives) {
    if (d.bus != bus) continue;
    o.drives.push_back({d.joint, d.node, d.counts_per_unit, d.velocity_offset});
  }
  return o;
}

}  // namespace ace::app
