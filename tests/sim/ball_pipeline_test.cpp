// The perception chain end to end on rendered masks: flights of the physics module, each camera's
// mask rendered, encoded into datagrams, assembled into frames and run through the ball pipeline
// (blobs, choice, triangulation, tracker); with all nine cameras, with four of them dropped, and
// with many false blobs.
#include "ace/perception/ball_pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "ace/core/random.hpp"
#include "ace/sim/camera_masks.hpp"
#include "default_rig.hpp"
#include "test_scale.hpp"

namespace ace::sim {
namespace {

using namespace ace::perception;

constexpr int kFlights = std::max(1, 12 / test::kSweepDivisor);

struct ChainErrors {
  double point_rms = 0.0;     // triangulated positions [m]
  double position_rms = 0.0;  // tracked [m]
  double velocity_rms = 0.0;  // tracked [m/s]
  double triangulated = 0.0;  // fraction of frames
  std::uint64_t restarts = 0;
  std::uint64_t gated = 0;
};

// Returns from the human's side at 6 to 9 m/s that bounce on the robot's half, 200 Hz frames
// until the ball passes x = -1.6 (behind the robot's end line, where it is hit), the cameras in
// `dropped` sending nothing. Tracked errors count from the 10th frame of each flight on.
ChainErrors RunFlights(const CameraMaskParams& masks, const std::set<int>& dropped, int flights) {
  const std::vector<CameraModel> rig = test::DefaultRig();
  const physics::PhysicsParams physics;
  const physics::BallPredictor predictor(physics);
  CameraMaskRenderer renderer(rig, masks, 5);
  FrameAssemblerSettings assembly;
  for (const CameraModel& camera : rig)
    assembly.camera_ids.push_back(static_cast<std::uint16_t>(camera.calibration().id));
  FrameAssembler assembler(assembly);
  BallPipeline pipeline(rig, physics, BallPipelineSettings{});
  core::Rng rng(6);
  std::vector<MaskRun> runs;
  double point_sq = 0.0, p_sq = 0.0, v_sq = 0.0;
  int points = 0, tracked = 0, frames = 0;
  std::uint64_t trigger = 0;
  double clock = 0.0;  // flights one after another, 1 s apart
  for (int flight = 0; flight < flights; ++flight) {
    physics::BallState start;
    physics::Trajectory trajectory;
    do {
      start.p = {rng.Uniform(1.4, 1.8), rng.Uniform(-0.4, 0.4), rng.Uniform(0.2, 0.4)};
      start.v = {rng.Uniform(-9.0, -6.0), rng.Uniform(-0.6, 0.6), rng.Uniform(0.5, 2.0)};
      start.w = {rng.Uniform(-30.0, 30.0), rng.Uniform(-200.0, 0.0), rng.Uniform(-30.0, 30.0)};
      predictor.Predict(start, 0.0, 0.6, 0.005, trajectory);
    } while (trajectory.events.empty() ||
             trajectory.events[0].surface != physics::ContactSurface::kTable ||
             trajectory.events[0].p.x() > 0.0);
    pipeline.tracker().SetSpin(start.w);
    for (std::size_t i = 0; i < trajectory.samples.size(); ++i) {
      const physics::BallState& s = trajectory.samples[i].state;
      if (s.p.x() < -1.6) break;
      ++trigger;
      const double t = clock + trajectory.samples[i].t;
      for (std::size_t k = 0; k < rig.size(); ++k) {
        if (dropped.count(static_cast<int>(k))) continue;
        renderer.Render(k, s.p, s.v, physics.ball.radius, {}, runs);
        MaskHeader header;
        header.camera_id = static_cast<std::uint16_t>(rig[k].calibration().id);
        header.trigger_index = trigger;
        header.exposure_ns = static_cast<std::int64_t>(std::llround(t * 1e9));
        header.width = 1440;
        header.height = 1080;
        for (const auto& datagram : EncodeMask(header, runs))
          assembler.Push(datagram, 0);
      }
      // (with cameras dropped the frame goes on at its deadline)
      const auto frame = assembler.Pop(dropped.empty() ? 0 : 10'000'000);
      EXPECT_TRUE(frame.has_value());
      if (!frame) continue;
      const BallFrameResult& result = pipeline.Process(*frame, t);
      ++frames;
      if (result.status == TriangulationStatus::kOk) {
        point_sq += (result.point.p - s.p).squaredNorm();
        ++points;
      }
      if (i >= 10 && result.update == TrackUpdate::kUpdated) {
        p_sq += (pipeline.tracker().state().p - s.p).squaredNorm();
        v_sq += (pipeline.tracker().state().v - s.v).squaredNorm();
        ++tracked;
      }
    }
    clock += 1.0;
  }
  ChainErrors e;
  e.point_rms = std::sqrt(point_sq / points);
  e.position_rms = std::sqrt(p_sq / tracked);
  e.velocity_rms = std::sqrt(v_sq / tracked);
  e.triangulated = static_cast<double>(points) / frames;
  e.restarts = pipeline.tracker().count(TrackUpdate::kRestarted);
  e.gated = pipeline.tracker().count(TrackUpdate::kGated);
  return e;
}

void Record(const char* name, const ChainErrors& e) {
  ::testing::Test::RecordProperty(std::string(name) + "_point_rms_mm",
                                  std::to_string(1e3 * e.point_rms));
  ::testing::Test::RecordProperty(std::string(name) + "_position_rms_mm",
                                  std::to_string(1e3 * e.position_rms));
  ::testing::Test::RecordProperty(std::string(name) + "_velocity_rms_m_s",
                                  std::to_string(e.velocity_rms));
  ::testing::Test::RecordProperty(std::string(name) + "_triangulated",
                                  std::to_string(e.triangulated));
}

TEST(BallPipeline, TracksRenderedFlightsToMillimetresWithAllCameras) {
  // (the sanitizer build flies a tenth of the flights: test_scale.hpp)
  const ChainErrors e = RunFlights(CameraMaskParams{}, {}, kFlights);
  Record("nine", e);
  EXPECT_EQ(e.triangulated, 1.0);
  EXPECT_LT(e.point_rms, 1e-3);
  EXPECT_LT(e.position_rms, 1e-3);
  EXPECT_LT(e.velocity_rms, 0.05);
  EXPECT_EQ(e.restarts, 0u);
  EXPECT_EQ(e.gated, 0u);  // (before blobs cut by the image's edge were refused, 5 of 700 were)
}

TEST(BallPipeline, KeepsTrackingWithFourOfNineCamerasDropped) {
  // Cameras 0, 2, 4 and 6 send nothing: the rest see every point of the volume at least once
  // less, some not at all; the loss is measured against the nine-camera run.
  const ChainErrors all = RunFlights(CameraMaskParams{}, {}, kFlights);
  const ChainErrors five = RunFlights(CameraMaskParams{}, {0, 2, 4, 6}, kFlights);
  Record("five", five);
  EXPECT_GT(five.triangulated, 0.9);
  EXPECT_LT(five.position_rms, 3e-3);
  EXPECT_LT(five.velocity_rms, 0.1);
  EXPECT_GT(five.point_rms, all.point_rms);  // fewer views: a loss, and a measured one
  EXPECT_EQ(five.restarts, 0u);
}

TEST(BallPipeline, ManyFalseBlobsCostNothing) {
  CameraMaskParams noisy;
  noisy.false_blobs = 3.0;
  const ChainErrors e = RunFlights(noisy, {}, std::max(1, 8 / test::kSweepDivisor));
  Record("false_blobs", e);
  EXPECT_EQ(e.triangulated, 1.0);
  EXPECT_LT(e.position_rms, 1e-3);
  EXPECT_LT(e.velocity_rms, 0.05);
}

}  // namespace
}  // namespace ace::sim
