// One frame through blobs, the ball's choice, triangulation and the tracker.
#include "ace/perception/ball_pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ace::perception {

PerceptionConfig ParsePerceptionConfig(const core::ConfigNode& perception) {
  using core::NumberRange;
  PerceptionConfig c;
  c.calibration = perception.String("calibration");
  const core::ConfigNode p = perception.Child("pipeline");
  c.deadline_ns = static_cast<std::int64_t>(
      std::llround(1e9 * p.Number("deadline", NumberRange::Positive(1.0), "s")));
  BallPipelineSettings& s = c.pipeline;
  s.gate = p.Number("gate", NumberRange::Positive(1000.0), "px");
  s.pixel_sigma = p.Number("pixel_sigma", NumberRange::Positive(100.0), "px");
  s.acquisition_min_radius =
      p.Number("acquisition_min_radius", NumberRange::Positive(1000.0), "px");
  s.acquisition_max_radius =
      p.Number("acquisition_max_radius", NumberRange::Positive(1000.0), "px");
  if (s.acquisition_min_radius > s.acquisition_max_radius) {
    throw core::ConfigError(p.path() +
                            ".acquisition_min_radius: expected at most acquisition_max_radius");
  }
  s.triangulator.inlier_threshold =
      p.Number("inlier_threshold", NumberRange::Positive(1000.0), "px");
  s.tracker.acceleration_noise =
      p.Number("acceleration_noise", NumberRange::NonNegative(1e4), "m^2/s^3");
  s.tracker.bounce_velocity_noise =
      p.Number("bounce_velocity_noise", NumberRange::NonNegative(100.0), "m/s");
  s.tracker.measurement_floor = p.Number("measurement_floor", NumberRange::NonNegative(1.0), "m");
  s.tracker.lost_after = p.Number("lost_after", NumberRange::Positive(10.0), "s");
  p.ExpectNoOtherKeys();
  return c;
}

BallPipeline::BallPipeline(std::vector<CameraModel> cameras, const physics::PhysicsParams& physics,
                           const BallPipelineSettings& settings)
    : cameras_(std::move(cameras)),
      settings_(settings),
      tracker_(physics, settings.tracker),
      extractor_(settings.max_runs_per_mask),
      views_(cameras_.size()) {
  if (cameras_.empty() || cameras_.size() > kMaxTriangulationViews) {
    throw std::invalid_argument("ball pipeline: expected 1 to 32 cameras");
  }
}

std::size_t BallPipeline::FindViews(const AssembledFrame& frame, const Eigen::Vector3d* predicted) {
  std::size_t count = 0;
  const std::size_t n = std::min(frame.masks.size(), cameras_.size());
  for (std::size_t k = 0; k < n; ++k) {
    const AssembledMask& mask = frame.masks[k];
    if (!mask.complete) continue;
    BallExpectation expectation;
    if (predicted) {
      const auto outline = ProjectBallOutline(cameras_[k], *predicted, settings_.ball_radius);
      if (!outline) continue;
      expectation = ExpectationFromOutline(*outline, settings_.gate);
    } else {
      expectation.min_radius = settings_.acquisition_min_radius;
      expectation.max_radius = settings_.acquisition_max_radius;
    }
    expectation.width = cameras_[k].calibration().width;
    expectation.height = cameras_[k].calibration().height;
    const auto blobs = extractor_.Extract(mask.runs);
    if (extractor_.overflowed()) {
      ++counts_.overflowed_masks;
      continue;
    }
    const auto chosen =
        SelectBallCandidate(blobs, expectation, settings_.shape, &counts_.candidates);
    if (!chosen) continue;
    views_[count++] = {&cameras_[k], {blobs[*chosen].u, blobs[*chosen].v}, settings_.pixel_sigma};
  }
  return count;
}

const BallFrameResult& BallPipeline::Process(const AssembledFrame& frame, double t) {
  ++counts_.frames;
  result_ = BallFrameResult{};
  result_.t = t;
  // The track moved to the frame's time once: its prediction gates, and the update corrects it.
  const bool have_prediction =
      tracker_.Status(t) == TrackStatus::kTracking && tracker_.PredictTo(t);
  const Eigen::Vector3d predicted = tracker_.state().p;
  std::size_t count = have_prediction ? FindViews(frame, &predicted) : 0;
  if (count < 2) {
    // No prediction, or the ball is not where it was predicted (a hit, a new ball): anywhere.
    result_.acquisition = true;
    ++counts_.acquisitions;
    count = FindViews(frame, nullptr);
  }
  result_.views = count;
  result_.status =
      Triangulate(std::span(views_.data(), count), settings_.triangulator, result_.point);
  ++counts_.by_status[static_cast<int>(result_.status)];
  if (result_.status == TriangulationStatus::kOk) {
    result_.update = tracker_.Update(t, result_.point.p, result_.point.covariance);
  }
  return result_;
}

}  // namespace ace::perception
