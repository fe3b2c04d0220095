#include "ace/sim/rig_masks.hpp"

#include <cmath>
#include <span>
#include <string>

#include "ace/core/config.hpp"
#include "ace/perception/mask_packet.hpp"

namespace ace::sim {
namespace {

std::int64_t PeriodsPerTrigger(double period, double command_period) {
  const double ratio = period / command_period;
  const auto periods = static_cast<std::int64_t>(std::llround(ratio));
  if (periods < 1 || std::abs(ratio - static_cast<double>(periods)) > 1e-9 * ratio) {
    throw core::ConfigError("sim.cameras.period: expected a multiple of the command period (" +
                            std::to_string(command_period) + " s)");
  }
  return periods;
}

}  // namespace

RigMasks::RigMasks(std::vector<perception::CameraModel> rig, const CameraMasksConfig& config,
                   double command_period, double ball_radius, const WorldRobotConfig& robot,
                   std::uint64_t seed, std::int64_t clock_origin_ns)
    : config_(config),
      periods_per_trigger_(PeriodsPerTrigger(config.period, command_period)),
      command_period_(command_period),
      racket_radius_(robot.racket.radius),
      ball_radius_(ball_radius),
      clock_origin_ns_(clock_origin_ns),
      collision_(robot.urdf, robot.collision),
      renderer_(std::move(rig), config.masks, seed) {}

bool RigMasks::Render(double t, const physics::BallState& ball, const RobotState& robot) {
  const std::int64_t step = std::llround(t / command_period_);
  if (step % periods_per_trigger_ != 0) return false;
  const auto trigger = static_cast<std::uint64_t>(step / periods_per_trigger_);
  // (a time reported twice, were an episode to start where the last ended, renders once)
  if (last_trigger_ && trigger <= *last_trigger_) return false;
  last_trigger_ = trigger;
  RacketDisc racket;
  racket.centre = robot.racket.translation();
  racket.normal = robot.racket.linear().col(2);
  racket.radius = racket_radius_;
  collision_.PosedShapes(robot.q, posed_);
  capsules_.clear();
  boxes_.clear();
  for (const robot::CollisionModel::PosedShape& s : posed_) {
    using Kind = robot::CollisionShape::Kind;
    if (s.shape->kind == Kind::kCapsule) capsules_.push_back(s.shape->capsule);
    if (s.shape->kind == Kind::kBox && s.body != "racket") boxes_.push_back(s.shape->box);
  }
  CameraOccluders occluders;
  occluders.capsules = capsules_;
  occluders.boxes = boxes_;
  occluders.discs = std::span(&racket, 1);
  const std::int64_t exposure = clock_origin_ns_ + std::llround(t * 1e9);
  const std::int64_t arrival = clock_origin_ns_ + std::llround((t + config_.latency) * 1e9);
  const auto& cameras = renderer_.cameras();
  for (std::size_t k = 0; k < cameras.size(); ++k) {
    renderer_.Render(k, ball.p, ball.v, ball_radius_, occluders, runs_);
    perception::MaskHeader header;
    const perception::CameraCalibration& c = cameras[k].calibration();
    header.camera_id = static_cast<std::uint16_t>(c.id);
    header.trigger_index = trigger;
    header.exposure_ns = exposure;
    header.width = static_cast<std::uint16_t>(c.width);
    header.height = static_cast<std::uint16_t>(c.height);
    for (auto& bytes : perception::EncodeMask(header, runs_, config_.max_datagram))
      pending_.push_back({exposure, arrival, k, std::move(bytes)});
  }
  return true;
}

}  // namespace ace::sim
