#include "ace/app/can_cycle.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "ace/io/socket_can_bus.hpp"

namespace ace::app {
namespace {

constexpr std::int64_t kBinNs = 1000;
// Arming walks each drive through three transitions, a cycle or two each: a second is plenty.
constexpr std::int64_t kArmingTimeoutNs = 1'000'000'000;

// Copies a histogram's bins up to the last non-empty one (the rest are zero).
int CopyBins(const core::DurationHistogram& h, std::array<std::uint32_t, kHistogramBins>& out) {
  const auto& bins = h.bins();
  int last = -1;
  for (std::size_t i = 0; i < bins.size() && i < out.size(); ++i) {
    out[i] = static_cast<std::uint32_t>(std::min<std::uint64_t>(bins[i], UINT32_MAX));
    if (bins[i] != 0) last = static_cast<int>(i);
  }
  return last + 1;
}

}  // namespace

const char* ToString(Motion motion) {
  switch (motion) {
    case Motion::kDisarmed:
      return "disarmed";
    case Motion::kArming:
      return "arming";
    case Motion::kArmed:
      return "armed";
    case Motion::kStopping:
      return "stopping";
    case Motion::kFault:
      return "fault";
  }
  return "?";
}

CanCycle::CanCycle(const AceConfig& config, core::Clock& clock)
    : clock_(&clock),
      sim_(config.daemon.mode != DaemonMode::kLive),
      period_s_(config.daemon.cycle),
      period_ns_(std::llround(config.daemon.cycle * 1e9)),
      diagnostics_every_(std::max<std::int64_t>(
          1, std::llround(config.daemon.diagnostics_period / config.daemon.cycle))),
      robot_samples_(config.daemon.recorder_queue),
      diagnostics_(64),
      wake_latency_(0, kBinNs, static_cast<int>(kHistogramBins)),
      period_(0, kBinNs, static_cast<int>(kHistogramBins)),
      run_wake_latency_(0, kBinNs, 2 * static_cast<int>(kHistogramBins)),
      run_period_(0, kBinNs, 2 * static_cast<int>(kHistogramBins)) {
  const DaemonConfig& d = config.daemon;
  if (d.drives.size() > kMaxJoints || d.buses.size() > kMaxBuses) {
    throw std::invalid_argument("ace-controller: at most " + std::to_string(kMaxJoints) +
                                " joints on " + std::to_string(kMaxBuses) + " buses");
  }
  if (config.joint_limits.size() != d.drives.size()) {
    throw std::invalid_argument(
        "ace-controller: robot.limits and daemon.can.drives differ in size");
  }
  std::vector<int> bus_index(d.buses.size(), -1);
  for (std::size_t b = 0; b < d.buses.size(); ++b) {
    const io::Cia402MasterOptions options = MasterOptions(d, b);
    if (options.drives.empty()) continue;  // a bus without drives is not opened
    bus_index[b] = static_cast<int>(buses_.size());
    Bus bus;
    const CanBusConfig& cfg = d.buses[b];
    if (sim_) {
      io::InProcessCanBusOptions o;
      o.name = cfg.name;
      o.rates = cfg.rates;
      o.fd = cfg.fd;
      o.tx_queue_frames = 64;
      o.rx_queue_frames = 512;
      bus.network = std::make_unique<io::InProcessCanNetwork>(clock, o);
      bus.bus = &bus.network->AddNode();
    } else {
      io::SocketCanOptions o;
      o.interface = cfg.interface;
      o.fd = cfg.fd;
      bus.socket = std::make_unique<io::SocketCanBus>(o);
      bus.bus = bus.socket.get();
    }
    bus.master = std::make_unique<io::Cia402Master>(*bus.bus, clock, options);
    bus.setpoints.resize(options.drives.size());
    bus.load = io::Cia402CycleLoad(options);
    buses_.push_back(std::move(bus));
  }
  for (std::size_t j = 0; j < d.drives.size(); ++j) {
    const DriveConfig& drive = d.drives[j];
    Joint joint;
    joint.bus = static_cast<std::size_t>(bus_index[drive.bus]);
    Bus& bus = buses_[joint.bus];
    joint.index = bus.drives.size();
    joint.limits = config.joint_limits.joints[j];
    if (sim_) {
      sim::Cia402DriveOptions o;
      o.node = drive.node;
      o.counts_per_unit = drive.counts_per_unit;
      o.fd = d.buses[drive.bus].fd;
      o.dynamics = config.joint_dynamics.joints[j];
      o.command_period = config.joint_dynamics.command_period;
      o.initial = {config.world.robot.ready.at(j), 0.0};
      bus.drives.push_back(
          std::make_unique<sim::SimulatedCia402Drive>(bus.network->AddNode(), clock, o));
    } else {
      bus.drives.emplace_back();  // keeps the index count; live drives are real
    }
    joints_.push_back(joint);
  }
  if (d.estop_bus >= 0) {
    const int b = bus_index[static_cast<std::size_t>(d.estop_bus)];
    if (b < 0) {
      throw std::invalid_argument("ace-controller: daemon.estop.bus " +
                                  d.buses[static_cast<std::size_t>(d.estop_bus)].name +
                                  " has no drives, so it is not opened");
    }
    Bus& bus = buses_[static_cast<std::size_t>(b)];
    estop_ = std::make_unique<io::EstopInput>(d.estop_id, std::llround(d.estop_timeout * 1e9));
    bus.master->SetListener(estop_.get());
    if (sim_) {
      // A permit every fifth of the timeout: a lost frame or two is no stop.
      safety_ = std::make_unique<sim::SimulatedSafetyController>(
          bus.network->AddNode(), clock, d.estop_id, std::llround(d.estop_timeout * 0.2e9));
    }
  }
  arm_pending_ = d.arm_on_start;
}

void CanCycle::DiscardRecorded() {
  RobotSample r;
  while (robot_samples_.TryPop(r)) {
  }
  static thread_local DiagnosticsSample d;  // 16 kB: not on the stack
  while (diagnostics_.TryPop(d)) {
  }
}

io::Cia402Fault CanCycle::bus_fault(std::size_t bus) const {
  const std::uint64_t word = bus_fault_[bus].load(std::memory_order_acquire);
  io::Cia402Fault f;
  f.kind = static_cast<io::Cia402FaultKind>(word & 0xFF);
  f.drive = static_cast<int>((word >> 8) & 0xFF) - 1;
  f.code = static_cast<std::uint32_t>(word >> 32);
  return f;
}

sim::SimulatedCia402Drive* CanCycle::simulated_drive(std::size_t j) {
  const Joint& joint = joints_[j];
  return buses_[joint.bus].drives[joint.index].get();
}

std::vector<std::string> CanCycle::bus_names() const {
  std::vector<std::string> names;
  for (const Bus& bus : buses_)
    names.push_back(bus.master->options().bus_name);
  return names;
}

io::InProcessCanNetwork* CanCycle::sim_network(std::size_t bus) {
  return buses_[bus].network.get();
}

void CanCycle::Run(const core::PeriodicTick& tick) {
  ++cycles_;
  missed_ += static_cast<std::uint64_t>(tick.missed);
  wake_latency_.Record(tick.wake_latency_ns());
  run_wake_latency_.Record(tick.wake_latency_ns());
  if (last_wake_ns_ >= 0) {
    period_.Record(tick.wake_ns - last_wake_ns_);
    run_period_.Record(tick.wake_ns - last_wake_ns_);
  }
  last_wake_ns_ = tick.wake_ns;

  TakeCommand();
  ComputeSetpoints(tick);
  for (Bus& bus : buses_)
    bus.master->Cycle(bus.setpoints);
  if (sim_) {
    // The drives answer as separate devices would: half a cycle later, once the SYNC and the
    // RPDOs have crossed the bus (which takes as long after a late cycle as after any other).
    std::int64_t poll_at = tick.deadline_ns + period_ns_ / 2;
    for (const Bus& bus : buses_)
      poll_at = std::max(poll_at, bus.network->IdleAtNs());
    clock_->SleepUntil(poll_at);
    for (Bus& bus : buses_) {
      for (auto& drive : bus.drives)
        drive->Poll();
    }
    if (safety_) safety_->Poll();
  }
  UpdateMotion();
  Publish(tick);
}

bool CanCycle::AnyBusFault() const {
  for (const Bus& bus : buses_) {
    if (bus.master->phase() == io::Cia402Phase::kFault) return true;
  }
  return false;
}

bool CanCycle::AllBusesRunning() const {
  for (const Bus& bus : buses_) {
    if (bus.master->phase() != io::Cia402Phase::kRunning) return false;
  }
  return true;
}

bool CanCycle::AnyDriveNotDisabled() const {
  for (const Bus& bus : buses_) {
    // A bus that is down cannot disable its drives; their own loss-of-SYNC handling does.
    if (bus.master->phase() == io::Cia402Phase::kFault) continue;
    for (std::size_t i = 0; i < bus.setpoints.size(); ++i) {
      const io::cia402::State s = bus.master->feedback(i).state;
      if (s != io::cia402::State::kSwitchOnDisabled &&
          s != io::cia402::State::kNotReadyToSwitchOn && s != io::cia402::State::kFault) {
        return true;
      }
    }
  }
  return false;
}

void CanCycle::TakeCommand() {
  auto command = static_cast<MotionCommand>(command_.exchange(
      static_cast<std::uint32_t>(MotionCommand::kNone), std::memory_order_acq_rel));
  if (shutdown_flag_.load(std::memory_order_acquire) && !shutdown_requested_) {
    command = MotionCommand::kStop;
  }
  const bool permitted = estop_permitted();
  const Motion before = motion();
  if (!permitted && (before == Motion::kArmed || before == Motion::kArming)) {
    // The emergency-stop input: the controlled stop, then the drives disabled.
    ++estop_stops_;
    StartBraking();
    motion_.store(Motion::kStopping, std::memory_order_release);
  }
  // arm_on_start: once every bus is configured, never before (a bus failing its start-up must
  // not leave another bus's drives enabled); and only if the emergency-stop input permits then:
  // releasing an emergency stop must never start the machine by itself (IEC 60204-1), so a
  // stop pressed at that moment cancels it and a command is needed.
  if (command == MotionCommand::kNone && arm_pending_ && AllBusesRunning()) {
    arm_pending_ = false;
    if (permitted) {
      command = MotionCommand::kArm;
    } else {
      ++rejected_commands_;
    }
  }
  const Motion m = motion();
  switch (command) {
    case MotionCommand::kNone:
      return;
    case MotionCommand::kArm:
      // Only from rest: every bus configured and running, no controlled stop still braking, no
      // drive still being disabled.
      if ((m != Motion::kDisarmed && m != Motion::kFault) || !AllBusesRunning() || braking_ ||
          AnyDriveNotDisabled() || shutdown_requested_ || !permitted) {
        ++rejected_commands_;
        return;
      }
      arming_since_ns_ = last_wake_ns_;
      for (Bus& bus : buses_) {
        bus.master->RequestEnable(true);
      }
      have_segment_ = false;  // a segment from before is stale
      motion_.store(Motion::kArming, std::memory_order_release);
      return;
    case MotionCommand::kStop:
      shutdown_requested_ = true;
      arm_pending_ = false;
      [[fallthrough]];
    case MotionCommand::kDisarm:
      if (m == Motion::kArmed || m == Motion::kArming) {
        StartBraking();
        motion_.store(Motion::kStopping, std::memory_order_release);
      }
      return;
  }
}

void CanCycle::StartBraking() {
  for (Joint& joint : joints_) {
    const double qdd = (joint.qd_cmd - joint.qd_cmd_previous) / period_s_;
    joint.brake.Start(joint.q_cmd, joint.qd_cmd, qdd, joint.limits);
  }
  braking_ = true;
}

void CanCycle::ComputeSetpoints(const core::PeriodicTick& tick) {
  const Motion m = motion();
  if (setpoints_.Take() && m == Motion::kArmed && !braking_) have_segment_ = true;
  // The segment's sample for this cycle, if it has one.
  int sample = -1;
  const SetpointSegment& segment = setpoints_.Front();
  if (have_segment_ && m == Motion::kArmed && !braking_ && segment.period_ns > 0) {
    const std::int64_t offset = tick.deadline_ns - segment.start_ns;
    const std::int64_t i = (offset + segment.period_ns / 2) / segment.period_ns;
    if (offset >= -segment.period_ns / 2 && i < segment.samples) {
      sample = static_cast<int>(i);
    } else if (offset >= 0 && i >= segment.samples) {
      have_segment_ = false;  // ran out: stop from where it left the joints
      bool moving = false;
      for (const Joint& joint : joints_)
        moving = moving || joint.qd_cmd != 0.0;
      if (moving) StartBraking();
    }
  }
  if (sample < 0 && !braking_ && m == Motion::kArmed) {
    // No sample for this cycle (a segment not begun yet, or none) while the joints move: a
    // hold would be a velocity step. Stop under control instead.
    bool moving = false;
    for (const Joint& joint : joints_)
      moving = moving || joint.qd_cmd != 0.0;
    if (moving) StartBraking();
  }
  if (sample >= 0) {
    // The policy thread checks its plans; the CAN thread still refuses what no drive must get:
    // values beyond the limits, and a jump from the last setpoint no velocity could make.
    for (std::size_t j = 0; j < joints_.size(); ++j) {
      const double q = segment.q[static_cast<std::size_t>(sample)][j];
      const double qd = segment.qd[static_cast<std::size_t>(sample)][j];
      const robot::JointLimit& l = joints_[j].limits;
      const double max_step = 1.5 * l.velocity * period_s_;
      if (!std::isfinite(q) || !std::isfinite(qd) || q < l.position_min || q > l.position_max ||
          std::abs(qd) > l.velocity || std::abs(q - joints_[j].q_cmd) > max_step) {
        ++rejected_setpoints_;
        sample = -1;
        have_segment_ = false;
        StartBraking();
        break;
      }
    }
  }
  bool all_at_rest = true;
  for (std::size_t j = 0; j < joints_.size(); ++j) {
    Joint& joint = joints_[j];
    joint.qd_cmd_previous = joint.qd_cmd;
    const io::DriveFeedback& fb = Feedback(joint);
    const bool enabled = fb.state == io::cia402::State::kOperationEnabled;
    if (braking_) {
      joint.brake.Step(period_s_);
      joint.q_cmd = joint.brake.q();
      joint.qd_cmd = joint.brake.qd();
      all_at_rest = all_at_rest && joint.brake.at_rest();
    } else if (sample >= 0) {
      joint.q_cmd = segment.q[static_cast<std::size_t>(sample)][j];
      joint.qd_cmd = segment.qd[static_cast<std::size_t>(sample)][j];
    } else {
      // Hold: where the drive is until it is enabled, then where it was enabled.
      if (!enabled) joint.q_cmd = fb.position;
      joint.qd_cmd = 0.0;
    }
    buses_[joint.bus].setpoints[joint.index] = {joint.q_cmd, joint.qd_cmd};
  }
  if (braking_ && all_at_rest) {
    braking_ = false;
    if (m == Motion::kStopping || m == Motion::kFault) {
      for (Bus& bus : buses_)
        bus.master->RequestEnable(false);
    }
  }
}

void CanCycle::UpdateMotion() {
  const Motion m = motion();
  bool drive_fault = false;
  bool all_enabled = !buses_.empty();
  for (std::size_t b = 0; b < buses_.size(); ++b) {
    const io::Cia402Master& master = *buses_[b].master;
    const io::Cia402Fault& f = master.fault();
    drive_fault = drive_fault || f.kind != io::Cia402FaultKind::kNone;
    all_enabled = all_enabled && master.AllOperationEnabled();
    bus_fault_[b].store(static_cast<std::uint64_t>(f.kind) |
                            static_cast<std::uint64_t>((f.drive + 1) & 0xFF) << 8 |
                            static_cast<std::uint64_t>(f.code) << 32,
                        std::memory_order_release);
  }
  // Any drive not yet disabled (enabled, quick stop, switched on).
  const bool any_enabled = AnyDriveNotDisabled();
  if (m == Motion::kArming && !all_enabled && last_wake_ns_ - arming_since_ns_ > kArmingTimeoutNs) {
    // A drive that does not come up (a fault that will not reset): give up, stop the others.
    ++arming_timeouts_;
    StartBraking();
    motion_.store(Motion::kFault, std::memory_order_release);
    return;
  }
  if ((drive_fault || AnyBusFault()) && m != Motion::kFault) {
    // The faulty bus's master stops its own drives (docs/can.md); the others brake under
    // control, then are disabled.
    if (m == Motion::kArmed || m == Motion::kArming || m == Motion::kStopping) {
      if (!braking_) StartBraking();
    } else {
      for (Bus& bus : buses_)
        bus.master->RequestEnable(false);
    }
    motion_.store(Motion::kFault, std::memory_order_release);
    return;
  }
  switch (m) {
    case Motion::kArming:
      if (all_enabled) motion_.store(Motion::kArmed, std::memory_order_release);
      break;
    case Motion::kStopping:
      if (!braking_ && !any_enabled) motion_.store(Motion::kDisarmed, std::memory_order_release);
      break;
    default:
      break;
  }
  const Motion now = motion();
  if (shutdown_requested_ && !braking_ && !any_enabled &&
      (now == Motion::kDisarmed || now == Motion::kFault)) {
    shutdown_done_.store(true, std::memory_order_release);
  }
}

void CanCycle::Publish(const core::PeriodicTick& tick) {
  RobotSample r;
  r.stamp_ns = tick.deadline_ns;
  r.cycle = tick.cycle;
  r.joints = static_cast<int>(joints_.size());
  for (std::size_t j = 0; j < joints_.size(); ++j) {
    const io::DriveFeedback& fb = Feedback(joints_[j]);
    r.q[j] = fb.position;
    r.qd[j] = fb.velocity;
    r.q_cmd[j] = joints_[j].q_cmd;
    r.qd_cmd[j] = joints_[j].qd_cmd;
    r.drive_state[j] = static_cast<std::uint8_t>(fb.state);
  }
  r.motion = motion();
  if (recording_ && !robot_samples_.TryPush(r)) dropped_.fetch_add(1, std::memory_order_relaxed);
  latest_robot_.Write(r);

  if (++cycles_since_diagnostics_ < diagnostics_every_) return;
  cycles_since_diagnostics_ = 0;
  DiagnosticsSample& d = diagnostics_sample_;
  d.stamp_ns = tick.deadline_ns;
  d.cycles = cycles_;
  d.missed_cycles = missed_;
  d.wake_p50_ns = wake_latency_.QuantileNs(0.5);
  d.wake_p99_ns = wake_latency_.QuantileNs(0.99);
  d.wake_max_ns = wake_latency_.max_ns();
  d.period_min_ns = period_.min_ns();
  d.period_p50_ns = period_.QuantileNs(0.5);
  d.period_p99_ns = period_.QuantileNs(0.99);
  d.period_max_ns = period_.max_ns();
  d.wake_bins = CopyBins(wake_latency_, d.wake_histogram);
  d.period_bins = CopyBins(period_, d.period_histogram);
  d.recorder_drops = dropped_.load(std::memory_order_relaxed);
  d.rejected_setpoints = rejected_setpoints_;
  d.rejected_commands = rejected_commands_;
  d.estop_configured = estop_ != nullptr;
  d.estop_permitted = estop_permitted();
  d.estop_stops = estop_stops_;
  d.arming_timeouts = arming_timeouts_;
  d.buses = static_cast<int>(buses_.size());
  for (std::size_t b = 0; b < buses_.size(); ++b) {
    const Bus& bus = buses_[b];
    BusSample& s = d.bus[b];
    s.phase = bus.master->phase();
    s.bus_state = bus.bus->state();
    s.fault = bus.master->fault();
    s.load = bus.load;
    s.bus = bus.bus->counters();
    s.master = bus.master->counters();
  }
  wake_latency_.Clear();
  period_.Clear();
  if (recording_ && !diagnostics_.TryPush(d)) dropped_.fetch_add(1, std::memory_order_relaxed);
  latest_diagnostics_.Write(d);
}

}  // namespace ace::app
