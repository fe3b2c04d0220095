#include "ace/app/controller_messages.hpp"

namespace ace::app {

msgs::RobotState ToMessage(const RobotSample& r) {
  msgs::RobotState m;
  m.stamp_ns(r.stamp_ns);
  m.cycle(r.cycle);
  const auto n = static_cast<std::size_t>(r.joints);
  m.q().assign(r.q.begin(), r.q.begin() + static_cast<std::ptrdiff_t>(n));
  m.qd().assign(r.qd.begin(), r.qd.begin() + static_cast<std::ptrdiff_t>(n));
  m.q_cmd().assign(r.q_cmd.begin(), r.q_cmd.begin() + static_cast<std::ptrdiff_t>(n));
  m.qd_cmd().assign(r.qd_cmd.begin(), r.qd_cmd.begin() + static_cast<std::ptrdiff_t>(n));
  m.drive_state().assign(r.drive_state.begin(),
                         r.drive_state.begin() + static_cast<std::ptrdiff_t>(n));
  m.motion(static_cast<std::uint8_t>(r.motion));
  return m;
}

msgs::CanDiagnostics ToMessage(const DiagnosticsSample& d, const std::vector<std::string>& names) {
  msgs::CanDiagnostics m;
  m.stamp_ns(d.stamp_ns);
  m.cycles(d.cycles);
  m.missed_cycles(d.missed_cycles);
  m.wake_latency_p50_ns(d.wake_p50_ns);
  m.wake_latency_p99_ns(d.wake_p99_ns);
  m.wake_latency_max_ns(d.wake_max_ns);
  m.period_min_ns(d.period_min_ns);
  m.period_p50_ns(d.period_p50_ns);
  m.period_p99_ns(d.period_p99_ns);
  m.period_max_ns(d.period_max_ns);
  m.histogram_bin_ns(1000);
  m.wake_latency_histogram().assign(d.wake_histogram.begin(),
                                    d.wake_histogram.begin() + d.wake_bins);
  m.period_histogram().assign(d.period_histogram.begin(),
                              d.period_histogram.begin() + d.period_bins);
  m.recorder_drops(d.recorder_drops);
  m.rejected_setpoints(d.rejected_setpoints);
  m.rejected_commands(d.rejected_commands);
  m.arming_timeouts(d.arming_timeouts);
  m.estop_configured(d.estop_configured);
  m.estop_permitted(d.estop_permitted);
  m.estop_stops(d.estop_stops);
  for (int b = 0; b < d.buses; ++b) {
    const BusSample& s = d.bus[static_cast<std::size_t>(b)];
    msgs::CanBusStatus bus;
    bus.name(static_cast<std::size_t>(b) < names.size() ? names[static_cast<std::size_t>(b)]
                                                        : std::string());
    bus.phase(static_cast<std::uint8_t>(s.phase));
    bus.bus_state(static_cast<std::uint8_t>(s.bus_state));
    bus.fault_kind(static_cast<std::uint8_t>(s.fault.kind));
    bus.fault_drive(static_cast<std::int16_t>(s.fault.drive));
    bus.fault_code(s.fault.code);
    bus.load(s.load);
    bus.tx_frames(s.bus.tx_frames);
    bus.rx_frames(s.bus.rx_frames);
    bus.tx_queue_full(s.bus.tx_queue_full);
    bus.rx_overflows(s.bus.rx_overflows);
    bus.error_frames(s.bus.error_frames);
    bus.controller_overflows(s.bus.controller_overflows);
    bus.bus_off_events(s.bus.bus_off_events);
    bus.restarts(s.bus.restarts);
    bus.unexpected_frames(s.master.unexpected_frames);
    bus.malformed_frames(s.master.malformed_frames);
    bus.emergencies(s.master.emergencies);
    bus.missed_feedback(s.master.missed_feedback);
    m.buses().push_back(std::move(bus));
  }
  return m;
}

}  // namespace ace::app
