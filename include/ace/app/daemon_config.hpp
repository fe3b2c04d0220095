// The `daemon` section of the configuration: ace-controller's mode, threads, CAN buses and
// drives, supervisor and recorder (docs/configuration.md, docs/operations.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "ace/core/config.hpp"
#include "ace/io/cia402_master.hpp"
#include "ace/robot/joint_dynamics.hpp"

namespace ace::app {

// live: SocketCAN and the real sensors; sim: in-process buses with simulated drives, on the
// machine's clock; replay: the same simulated drives and a recorded sensor log, on a simulated
// clock driven by the log (app/controller_replay.hpp).
enum class DaemonMode { kLive, kSim, kReplay };

struct ThreadConfig {
  int priority = 0;       // SCHED_FIFO 1..99; 0 = SCHED_OTHER
  std::vector<int> cpus;  // empty = any
};

struct CanBusConfig {
  std::string name;       // the key in daemon.can.buses
  std::string interface;  // SocketCAN interface (live mode)
  io::CanBitRates rates;
  bool fd = false;
};

struct DriveConfig {
  std::string joint;
  std::size_t bus = 0;  // index into DaemonConfig::buses
  std::uint8_t node = 1;
  double counts_per_unit = 1.0;
  bool velocity_offset = false;
};

struct DaemonConfig {
  DaemonMode mode = DaemonMode::kSim;
  bool lock_memory = true;
  bool arm_on_start = false;
  double diagnostics_period = 0.1;  // [s]
  ThreadConfig can_thread;
  ThreadConfig supervisor_thread;
  ThreadConfig recorder_thread;
  double supervisor_period = 0.02;  // [s]
  double stale_after = 0.1;         // [s]
  std::size_t recorder_queue = 4096;
  ThreadConfig telemetry_thread;
  ThreadConfig perception_thread;
  // The cameras' mask datagrams over UDP (live and sim mode; replay reads them from the log).
  std::string perception_address = "0.0.0.0";
  std::vector<std::uint16_t> perception_ports;  // empty: no perception thread; 0: any free port
  ThreadConfig gcs_thread;
  ThreadConfig court_thread;
  // Sim mode's court (app::SimCourt): the simulator's shots in real time, the cameras' datagrams
  // to the perception's ports over loopback UDP.
  bool court = false;
  // The gaze-control units' command link (UDP, docs/protocols.md): one port per unit of
  // gcs.units, in its order, on `gcs_address` (live and sim mode; replay computes the commands
  // without sending them).
  std::string gcs_address = "127.0.0.1";
  std::vector<std::uint16_t> gcs_ports;  // empty: no gcs thread
  bool telemetry = true;
  int telemetry_domain = 0;
  double telemetry_period = 0.01;  // [s]
  double cycle = 1e-3;             // [s]
  double max_bus_load = 0.7;
  double boot_timeout = 2.0;  // [s]
  double sdo_timeout = 0.05;  // [s]
  int heartbeat_ms = 100;
  double heartbeat_timeout = 0.35;  // [s]
  int master_node = 127;            // the master's heartbeat, consumed by the drives (0: none)
  int master_heartbeat_ms = 50;
  int max_missed_feedback = 10;
  // The software emergency-stop input (io/estop_input.hpp): a safety controller's run-permit
  // frame on bus estop_bus (-1: none).
  int estop_bus = -1;
  std::uint32_t estop_id = 0x010;
  double estop_timeout = 0.05;  // [s]
  std::vector<CanBusConfig> buses;
  std::vector<DriveConfig> drives;  // in the robot's joint order
};

// Reads the `daemon` section; the drives must name the joints of `joints`, in their order, and
// gcs.ports (if any) give one port to each of the `gcs_units` gaze-control units. Throws
// core::ConfigError naming the key and what was expected.
DaemonConfig ParseDaemonConfig(const core::ConfigNode& section,
                               const robot::JointDynamicsConfig& joints, std::size_t gcs_units);

// The master options of bus `bus` (its drives, timing, load limit).
io::Cia402MasterOptions MasterOptions(const DaemonConfig& config, std::size_t bus);

}  // namespace ace::app
