#include "ace/spin/cmax_worker.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "ace/core/random.hpp"

namespace ace::spin {
namespace {

// A ball 3 m in front of a camera at the origin, printed with 60 spots (no symmetry a rotation
// could slide along), spinning at w about its centre: each event is a print point where it is at
// the event's time, on the side facing the camera. Time-ordered, 10 ms around t_ref = 0.
CmaxWindow SyntheticWindow(const Eigen::Vector3d& w, int events, std::uint64_t seed) {
  core::Rng rng(seed);
  std::vector<Eigen::Vector3d> spots;
  for (int i = 0; i < 60; ++i)
    spots.push_back(Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()).normalized());
  CmaxWindow window;
  window.ball_centre = Eigen::Vector3d(0.0, 3.0, 0.0);
  std::vector<double> times;
  for (int i = 0; i < events; ++i)
    times.push_back(rng.Uniform(-0.005, 0.005));
  std::sort(times.begin(), times.end());
  for (const double t : times) {
    while (true) {
      const auto spot = static_cast<std::size_t>(rng.Uniform(0.0, 60.0));
      const Eigen::Vector3d p = spots[std::min<std::size_t>(spot, 59)] +
                                0.03 * Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal());
      const Eigen::Vector3d now = Eigen::AngleAxisd(w.norm() * t, w.normalized()) * p.normalized();
      if (now.y() >= -0.2) continue;  // facing away from the camera (or at the limb)
      window.rays.push_back((window.ball_centre + 0.02 * now).normalized());
      window.times.push_back(t);
      break;
    }
  }
  return window;
}

const Eigen::Vector3d kSpin(300.0, -200.0, 400.0);  // 86 rps

// Polls `done` (which may consume what it checks) every millisecond, for up to 10 s.
bool WaitFor(const std::function<bool()>& done) {
  for (int i = 0; i < 10000; ++i) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return false;
}

TEST(CmaxWorker, AnEstimateIsTheEstimatorsOwnBitForBit) {
  const core::MonotonicClock clock;
  CmaxWorker worker(CmaxConfig{}, clock);
  worker.Start();
  const CmaxWindow window = SyntheticWindow(kSpin, 6000, 1);
  const Eigen::Vector3d start = kSpin * 1.08;
  CmaxJob* job = worker.Job(1);
  ASSERT_NE(job, nullptr);
  job->window = window;
  job->window_end_ns = 42;
  job->initial_w = start;
  const std::int64_t submitted_ns = clock.NowNs();
  ASSERT_TRUE(worker.Submit(1));
  CmaxEstimate estimate;
  ASSERT_TRUE(WaitFor([&] { return worker.Poll(&estimate, 1) == 1; }));
  const CmaxResult direct = CmaxEstimator().Estimate(window, start);
  ASSERT_EQ(direct.status, CmaxStatus::kOk);
  EXPECT_EQ(estimate.view, 1);
  EXPECT_EQ(estimate.window_end_ns, 42);
  EXPECT_LE(submitted_ns, estimate.started_ns);
  EXPECT_LE(estimate.started_ns, estimate.finished_ns);
  EXPECT_EQ(estimate.result.status, direct.status);
  EXPECT_EQ(estimate.result.w, direct.w);  // exactly: replay calls the estimator itself
  EXPECT_EQ(estimate.result.covariance, direct.covariance);
  EXPECT_EQ(estimate.result.evaluations, direct.evaluations);
  // And the synthetic print gives the spin back from 8 % off.
  EXPECT_LT((direct.w - kSpin).norm() / kSpin.norm(), 0.005);
  EXPECT_EQ(worker.counters().estimated, 1u);
  EXPECT_EQ(worker.counters().superseded, 0u);
}

TEST(CmaxWorker, ANewerWindowSupersedesOneStillWaiting) {
  const core::MonotonicClock clock;
  CmaxWorker worker(CmaxConfig{}, clock);  // not started: both windows wait
  const Eigen::Vector3d other(-250.0, 100.0, 350.0);
  for (const auto& [spin, end_ns] : {std::pair{kSpin, 1}, std::pair{other, 2}}) {
    CmaxJob* job = worker.Job(0);
    job->window = SyntheticWindow(spin, 3000, 2);
    job->window_end_ns = end_ns;
    job->initial_w = spin * 0.95;
    worker.Submit(0);
  }
  worker.Start();
  ASSERT_TRUE(WaitFor([&] { return worker.counters().estimated == 1; }));
  CmaxEstimate estimates[2];
  ASSERT_EQ(worker.Poll(estimates, 2), 1u);
  EXPECT_EQ(estimates[0].window_end_ns, 2);  // the newer window
  EXPECT_LT((estimates[0].result.w - other).norm() / other.norm(), 0.005);
  EXPECT_EQ(worker.counters().submitted, 2u);
  EXPECT_EQ(worker.counters().superseded, 1u);
}

TEST(CmaxWorker, AFullResultsQueueDropsAndCounts) {
  const core::MonotonicClock clock;
  CmaxWorker worker(CmaxConfig{}, clock, 1);  // room for one result
  for (std::size_t view = 0; view < kMaxCmaxViews; ++view) {
    CmaxJob* job = worker.Job(view);
    job->window = SyntheticWindow(kSpin, 1500, 3 + view);
    job->window_end_ns = static_cast<std::int64_t>(view);
    job->initial_w = kSpin;
    worker.Submit(view);
  }
  worker.Start();
  ASSERT_TRUE(WaitFor([&] { return worker.counters().estimated == kMaxCmaxViews; }));
  CmaxEstimate estimates[kMaxCmaxViews];
  EXPECT_EQ(worker.Poll(estimates, kMaxCmaxViews), 1u);
  EXPECT_EQ(estimates[0].view, 0);  // views are taken in order
  EXPECT_EQ(worker.counters().results_dropped, kMaxCmaxViews - 1);
}

TEST(CmaxWorker, AViewOutOfRangeIsRefusedAndAnEmptyWindowGivesNoEstimate) {
  const core::MonotonicClock clock;
  CmaxWorker worker(CmaxConfig{}, clock);
  EXPECT_EQ(worker.Job(kMaxCmaxViews), nullptr);
  EXPECT_FALSE(worker.Submit(kMaxCmaxViews));
  EXPECT_EQ(worker.counters().refused, 1u);
  worker.Start();
  CmaxJob* job = worker.Job(2);
  job->window = CmaxWindow{};
  job->initial_w = kSpin;
  worker.Submit(2);
  CmaxEstimate estimate;
  ASSERT_TRUE(WaitFor([&] { return worker.Poll(&estimate, 1) == 1; }));
  EXPECT_EQ(estimate.result.status, CmaxStatus::kTooFewEvents);
  EXPECT_EQ(worker.counters().no_estimate, 1u);
}

TEST(CmaxWorker, TheDestructorStopsAWorkerThatNeverStartedOrIsIdle) {
  const core::MonotonicClock clock;
  { CmaxWorker never_started(CmaxConfig{}, clock); }
  std::atomic<bool> set_up{false};
  {
    CmaxWorker idle(CmaxConfig{}, clock, 4, [&] { set_up.store(true); });
    idle.Start();
    ASSERT_TRUE(WaitFor([&] { return set_up.load(); }));
  }  // a destructor that did not wake the sleeping worker would hang here
}

}  // namespace
}  // namespace ace::spin
