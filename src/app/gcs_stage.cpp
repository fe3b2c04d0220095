#include "ace/app/gcs_stage.hpp"

#include <cmath>
#include <limits>

namespace ace::app {

msgs::GazeState ToGazeStateMessage(const GcsCommandSample& sample, const std::string& name) {
  constexpr double kUnknown = std::numeric_limits<double>::quiet_NaN();
  const spin::GazeCommand& c = sample.command;
  msgs::GazeState m;
  m.stamp_ns(sample.stamp_ns);
  m.unit(sample.unit);
  m.name(name);
  m.mirror({kUnknown, kUnknown});
  m.focus(kUnknown);
  m.command_mirror({c.state.mirror[0], c.state.mirror[1]});
  m.command_focus(c.state.focus);
  m.command_rate({c.rate.mirror[0], c.rate.mirror[1], c.rate.focus});
  m.tracking(c.tracking);
  m.within_limits(c.within_limits);
  m.tracking_error_px(kUnknown);
  m.blur_px(kUnknown);
  return m;
}

GcsStage::GcsStage(const AceConfig& config)
    : tracker_(config.physics, config.perception.pipeline.tracker),
      period_ns_(std::llround(1e9 / config.gaze.rate_hz)) {
  controllers_.reserve(config.gaze.systems.size());
  for (const spin::GcsGeometry& g : config.gaze.systems)
    controllers_.emplace_back(g, config.gaze);
  commands_.resize(controllers_.size());
  for (std::size_t k = 0; k < commands_.size(); ++k)
    commands_[k].unit = static_cast<std::uint8_t>(k);
}

std::span<const GcsCommandSample> GcsStage::Step(std::int64_t now_ns) {
  const double now = static_cast<double>(now_ns) * 1e-9;
  for (std::size_t k = 0; k < controllers_.size(); ++k) {
    commands_[k].stamp_ns = now_ns;
    commands_[k].command = controllers_[k].Update(now, tracker_);
  }
  return commands_;
}

}  // namespace ace::app
