// The spin module's per-window paths allocate nothing after set-up: the decoder, the time
// surface, the fusion and handing windows to the CMax worker run on the pipeline's threads, the
// gaze control and its link on the gcs thread.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "ace/core/clock.hpp"
#include "ace/spin/cmax_worker.hpp"
#include "ace/spin/evt3.hpp"
#include "ace/spin/gaze.hpp"
#include "ace/spin/gcs_link.hpp"
#include "ace/spin/spin_fusion.hpp"
#include "ace/spin/time_surface.hpp"
#include "allocation_counter.hpp"
#include "source_tree.hpp"

namespace ace::spin {
namespace {

TEST(SpinPaths, DecodingSurfacesAndFusionDoNotAllocate) {
  // Set-up: a stream, the buffers, the surface.
  std::vector<Event> source;
  for (std::int64_t t = 0; t < 20000; t += 3) {
    source.push_back(Event{t, static_cast<std::uint16_t>(480 + t % 320),
                           static_cast<std::uint16_t>(200 + (t / 7) % 320),
                           static_cast<std::uint8_t>(t % 2)});
  }
  Evt3Encoder encoder;
  std::vector<std::uint8_t> stream;
  encoder.Encode(source, stream);
  std::vector<Event> events(4096);
  std::vector<ExternalTrigger> triggers(16);
  Evt3Decoder decoder;
  TimeSurface surface;
  std::vector<float> image(surface.size());
  SpinFusion fusion;
  SpinEstimate estimate;
  estimate.w = Eigen::Vector3d(0, 0, 600);

  const std::uint64_t before = test::AllocationCount();
  std::span<const std::uint8_t> rest(stream);
  std::size_t decoded = 0;
  while (!rest.empty()) {
    const Evt3Progress progress = decoder.Decode(rest, events, triggers);
    surface.Add(std::span(events).first(progress.events));
    decoded += progress.events;
    rest = rest.subspan(progress.bytes);
  }
  const std::optional<TimeSurfaceStats> stats = surface.Render(source.back().t_us, image);
  for (int view = 0; view < kMaxSpinViews; ++view) {
    estimate.view = view;
    estimate.source = SpinSource::kFast;
    fusion.Add(estimate);
    estimate.source = SpinSource::kCmax;  // confident: Fuse takes the CMax branch
    fusion.Add(estimate);
  }
  const FusedSpin fused = fusion.Fuse(0);
  const std::uint64_t after = test::AllocationCount();

  EXPECT_EQ(decoded, source.size());
  ASSERT_TRUE(stats.has_value());
  EXPECT_GT(stats->active_on + stats->active_off, 0u);
  EXPECT_TRUE(fused.valid);
  EXPECT_EQ(fused.source, SpinSource::kCmax);
  EXPECT_EQ(after, before) << (test::kCountsEveryAllocation ? "" : "(operator new only)");
}

TEST(SpinPaths, GazeControlAndItsLinkDoNotAllocate) {
  const core::ConfigDocument doc = core::ConfigDocument::FromFile(test::DefaultConfigPath());
  const GazeConfig config = ParseGazeConfig(doc.Root().Child("gcs"));
  const physics::PhysicsParams physics;
  perception::BallTracker tracker(physics, perception::BallTrackerSettings{});
  GazeController controller(config.systems[0], config);
  GcsCommandReceiver receiver("127.0.0.1", 0, 0);
  GcsCommandSender sender("127.0.0.1", receiver.port());
  int received = 0;
  const auto take = [&received](const GcsCommandDatagram&) { ++received; };

  const std::uint64_t before = test::AllocationCount();
  for (int i = 0; i < 40; ++i) {
    const double t = 0.005 * i;
    tracker.Update(t, Eigen::Vector3d(1.4 - 10.0 * t, 0.2, 1.0),
                   Eigen::Matrix3d::Identity() * 4e-6);
    const GazeCommand command = controller.Update(t + 0.001, tracker);
    sender.Send(command, 0, static_cast<std::int64_t>(i) * 5'000'000);
    receiver.Wait(100);
    receiver.Receive(take);
  }
  EXPECT_EQ(test::AllocationCount() - before, 0u);
  EXPECT_EQ(received, 40);
  EXPECT_GT(controller.counters().commands, controller.counters().home);
}

// The spin thread's side of the CMax worker: filling a view's job in place and submitting it,
// and polling for estimates. (The worker is not started: its CMax allocates its workspace.)
TEST(SpinPaths, HandingWindowsToTheCmaxWorkerDoesNotAllocate) {
  const core::MonotonicClock clock;
  CmaxWorker worker(CmaxConfig{}, clock);
  CmaxWindow window;
  for (int i = 0; i < 5000; ++i) {
    window.rays.push_back(Eigen::Vector3d(0.001 * (i % 50), 1.0, 0.001 * (i / 50)).normalized());
    window.times.push_back(1e-6 * i);
  }
  const auto submit = [&](std::size_t view, int k) {
    CmaxJob* job = worker.Job(view);
    job->window.rays.assign(window.rays.begin(), window.rays.end() - k);  // reuses the capacity
    job->window.times.assign(window.times.begin(), window.times.end() - k);
    job->window.t_ref = 0.0025;
    job->window_end_ns = k;
    job->initial_w = Eigen::Vector3d(0.0, 0.0, 600.0);
    worker.Submit(view);
  };
  for (std::size_t view = 0; view < kMaxCmaxViews; ++view) {
    for (int k = 0; k < 3; ++k)
      submit(view, 0);  // both slots the writer cycles through (the worker takes none) grow
  }
  CmaxEstimate estimates[4];
  const std::uint64_t before = test::AllocationCount();
  for (int k = 0; k < 20; ++k) {
    for (std::size_t view = 0; view < kMaxCmaxViews; ++view)
      submit(view, k);
  }
  const std::size_t polled = worker.Poll(estimates, 4);
  const std::uint64_t after = test::AllocationCount();
  EXPECT_EQ(polled, 0u);
  EXPECT_EQ(worker.counters().submitted, kMaxCmaxViews * 23u);
  EXPECT_EQ(after, before);
}

}  // namespace
}  // namespace ace::spin
