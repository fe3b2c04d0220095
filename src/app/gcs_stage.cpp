#include "ace/app/gcs_stage.hpp"

#include <TruthBall.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

#include "ace/app/sim_log.hpp"
#include "ace/io/mcap_reader.hpp"
#include "ace/msgs/cdr.hpp"
#include "log_channels.hpp"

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

std::vector<std::string> GcsStage::unit_names() const {
  std::vector<std::string> names;
  for (const spin::GazeController& c : controllers_)
    names.push_back(c.geometry().name);
  return names;
}

std::uint64_t GcsStage::tracking_commands() const {
  std::uint64_t n = 0;
  for (const spin::GazeController& c : controllers_) {
    const spin::GazeCounters& k = c.counters();
    n += k.commands - k.home - k.no_prediction;  // (the two kinds of a command not tracking)
  }
  return n;
}

std::span<const GcsCommandSample> GcsStage::Step(std::int64_t now_ns) {
  const double now = static_cast<double>(now_ns) * 1e-9;
  for (std::size_t k = 0; k < controllers_.size(); ++k) {
    commands_[k].stamp_ns = now_ns;
    commands_[k].command = controllers_[k].Update(now, tracker_);
  }
  return commands_;
}

std::vector<GazeUnitEvaluation> EvaluateGaze(const std::filesystem::path& log,
                                             const std::filesystem::path& truth_log,
                                             const spin::GazeConfig& gaze) {
  std::vector<msgs::TruthBall> truth;
  io::McapReader(truth_log).ReadMessages(
      [&](const io::McapMessage& m) {
        msgs::TruthBall b;
        if (msgs::DecodeCdr(m.data, b) && b.in_flight()) truth.push_back(b);
      },
      kTruthBallTopic);
  if (truth.empty()) throw std::runtime_error(truth_log.string() + ": no /truth/ball in flight");
  std::sort(truth.begin(), truth.end(), [](const msgs::TruthBall& a, const msgs::TruthBall& b) {
    return a.stamp_ns() < b.stamp_ns();
  });
  // The true ball at t_ns, linearly between two samples of one flight at most 1.5 ms apart.
  const auto truth_at = [&](std::int64_t t_ns) -> std::optional<Eigen::Vector3d> {
    const auto after =
        std::lower_bound(truth.begin(), truth.end(), t_ns,
                         [](const msgs::TruthBall& b, std::int64_t t) { return b.stamp_ns() < t; });
    if (after == truth.begin() || after == truth.end()) return std::nullopt;
    const auto before = std::prev(after);
    const std::int64_t gap = after->stamp_ns() - before->stamp_ns();
    if (gap > 1'500'000 || before->episode() != after->episode()) return std::nullopt;
    const double a = static_cast<double>(t_ns - before->stamp_ns()) / static_cast<double>(gap);
    return (1 - a) * FromArray(before->p()) + a * FromArray(after->p());
  };

  std::vector<GazeUnitEvaluation> units(gaze.systems.size());
  std::vector<std::vector<double>> errors(units.size());
  for (std::size_t k = 0; k < units.size(); ++k)
    units[k].name = gaze.systems[k].name;
  bool any = false;
  io::McapReader(log).ReadMessages([&](const io::McapMessage& m) {
    const std::string& topic = m.channel->topic;
    if (topic.rfind("/gcs/", 0) != 0 || topic.size() < 6 ||
        topic.compare(topic.size() - 6, 6, "/state") != 0)
      return;
    msgs::GazeState g;
    if (!msgs::DecodeCdr(m.data, g) || g.unit() >= units.size()) return;
    any = true;
    GazeUnitEvaluation& u = units[g.unit()];
    ++u.commands;
    if (!g.tracking()) return;
    ++u.tracking;
    // The ball beyond the mirrors' range: the controller says so, and cannot do better.
    if (!g.within_limits()) {
      ++u.out_of_limits;
      return;
    }
    const spin::GcsGeometry& unit = gaze.systems[g.unit()];
    const double lag = std::max(unit.mirror_dynamics[0].Lag(), unit.mirror_dynamics[1].Lag());
    const auto ball = truth_at(g.stamp_ns() + std::llround(lag * 1e9));
    if (!ball) return;
    spin::GcsState state;
    state.mirror = {g.command_mirror()[0], g.command_mirror()[1]};
    errors[g.unit()].push_back(spin::ImageOffset(unit, state, *ball).norm());
  });
  if (!any) throw std::runtime_error(log.string() + ": no gaze commands (/gcs/<k>/state)");
  for (std::size_t k = 0; k < units.size(); ++k) {
    const auto within =
        std::count_if(errors[k].begin(), errors[k].end(), [](double e) { return e <= 20.0; });
    units[k].within_20px =
        errors[k].empty() ? std::numeric_limits<double>::quiet_NaN()
                          : static_cast<double>(within) / static_cast<double>(errors[k].size());
    units[k].aim_px = Summarise(std::move(errors[k]));
  }
  return units;
}

}  // namespace ace::app
