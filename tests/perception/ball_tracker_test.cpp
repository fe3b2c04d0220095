// The ball tracker on flights of the physics module: accuracy and consistency of the estimate,
// bounces in the prediction, gating of outliers, restarts after a racket hit, loss, and the
// predicted trajectory at the robot's hitting plane.
#include "ace/perception/ball_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Cholesky>

#include "ace/core/random.hpp"
#include "allocation_counter.hpp"

namespace ace::perception {
namespace {

constexpr double kPeriod = 0.005;  // 200 Hz
constexpr double kNoise = 0.001;   // per axis [m]

// A return from the human towards the robot with topspin that clears the net and bounces on
// the robot's half (drawn again until it does).
physics::BallState Shot(const physics::BallPredictor& predictor, core::Rng& rng) {
  while (true) {
    physics::BallState s;
    s.p = {rng.Uniform(1.4, 1.8), rng.Uniform(-0.4, 0.4), rng.Uniform(0.2, 0.4)};
    s.v = {rng.Uniform(-9.0, -6.0), rng.Uniform(-0.6, 0.6), rng.Uniform(0.5, 2.0)};
    s.w = {rng.Uniform(-30.0, 30.0), rng.Uniform(-200.0, 0.0), rng.Uniform(-30.0, 30.0)};
    physics::Trajectory t;
    predictor.Predict(s, 0.0, 0.6, 0.01, t);
    if (!t.events.empty() && t.events[0].surface == physics::ContactSurface::kTable &&
        t.events[0].p.x() < 0.0) {
      return s;
    }
  }
}

struct Truth {
  physics::Trajectory trajectory;
  physics::BallState At(const physics::BallPredictor& predictor, double t) const {
    return *predictor.StateAt(trajectory, t);
  }
};

Eigen::Vector3d Noisy(const Eigen::Vector3d& p, core::Rng& rng) {
  return p + kNoise * Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal());
}

const Eigen::Matrix3d kR = Eigen::Matrix3d::Identity() * kNoise * kNoise;

TEST(BallTracker, ConvergesToTheFlightAndItsCovarianceDescribesTheError) {
  const physics::PhysicsParams physics;
  const physics::BallPredictor predictor(physics);
  core::Rng rng(1);
  double p_squared = 0.0, v_squared = 0.0, nees = 0.0;
  int samples = 0;
  int gated = 0;
  int updates = 0;
  for (int shot = 0; shot < 40; ++shot) {
    const physics::BallState start = Shot(predictor, rng);
    Truth truth;
    predictor.Predict(start, 0.0, 0.6, 0.001, truth.trajectory);
    ASSERT_FALSE(truth.trajectory.events.empty());
    BallTracker tracker(physics, BallTrackerSettings{});
    tracker.SetSpin(start.w);
    // (until 20 ms before the flight ends on the floor, where the prediction may end first)
    for (int k = 0; k * kPeriod <= truth.trajectory.last.t - 0.02; ++k) {
      const double t = k * kPeriod;
      const physics::BallState s = truth.At(predictor, t);
      const TrackUpdate u = tracker.Update(t, Noisy(s.p, rng), kR);
      if (k == 0) {
        ASSERT_EQ(u, TrackUpdate::kStarted);
      } else {
        // The gate refuses 1 in 1000 good measurements (chi-square at 0.999).
        ASSERT_TRUE(u == TrackUpdate::kUpdated || u == TrackUpdate::kGated) << shot << " " << k;
        gated += u == TrackUpdate::kGated;
        ++updates;
      }
      // Converged after 10 updates (50 ms); at a contact's instant the velocity jumps, and a
      // measurement within a millisecond of it cannot tell before from after.
      if (k < 10 || std::abs(t - truth.trajectory.events[0].t) < 0.001) continue;
      const TrackedBall& b = tracker.state();
      Eigen::Matrix<double, 6, 1> e;
      e << b.p - s.p, b.v - s.v;
      nees += e.dot(b.covariance.ldlt().solve(e));
      p_squared += (b.p - s.p).squaredNorm();
      v_squared += (b.v - s.v).squaredNorm();
      ++samples;
    }
  }
  EXPECT_LT(gated, updates / 200);  // (binomial: 2.4 expected of 2400, 12 would be 6 sigma)
  const double p_rms = std::sqrt(p_squared / samples);
  const double v_rms = std::sqrt(v_squared / samples);
  // Filtering: the position's error below a single measurement's (1.73 mm RMS in 3D), the
  // velocity's a few cm/s. The truth here follows the process model exactly, so the filter,
  // which allows for the model's error, must be conservative: a mean NEES below the state's 6
  // dimensions (measured 2.9), yet not far below (that would be a covariance too large to
  // gate with).
  EXPECT_LT(p_rms, 1.0e-3);
  EXPECT_LT(v_rms, 0.05);
  EXPECT_LT(nees / samples, 6.0);
  EXPECT_GT(nees / samples, 1.5);
  RecordProperty("p_rms_mm", std::to_string(1e3 * p_rms));
  RecordProperty("v_rms_m_s", std::to_string(v_rms));
  RecordProperty("mean_nees", std::to_string(nees / samples));
  RecordProperty("gated", std::to_string(gated) + " of " + std::to_string(updates));
}

TEST(BallTracker, PredictsTheCrossingOfTheHittingPlane) {
  // From 20 updates (100 ms) after the human's hit, the predicted crossing of x = -1.5 (the
  // robot's strike plane), after the bounce and 0.1 to 0.3 s ahead, within 2.5 cm and 5 ms of
  // the truth (a velocity error of 5 cm/s is 1.5 cm after 0.3 s).
  const physics::PhysicsParams physics;
  const physics::BallPredictor predictor(physics);
  core::Rng rng(2);
  double largest = 0.0;
  for (int shot = 0; shot < 20; ++shot) {
    const physics::BallState start = Shot(predictor, rng);
    physics::Trajectory truth;
    predictor.Predict(start, 0.0, 0.6, 0.001, truth);
    const auto crossing = predictor.FirstCrossingX(truth, -1.5);
    if (!crossing || crossing->t < 0.15) continue;
    BallTracker tracker(physics, BallTrackerSettings{});
    tracker.SetSpin(start.w);
    for (int k = 0; k <= 20; ++k)
      tracker.Update(k * kPeriod, Noisy(predictor.StateAt(truth, k * kPeriod)->p, rng), kR);
    physics::Trajectory predicted;
    tracker.PredictTrajectory(0.6, 0.001, predicted);
    const auto predicted_crossing = predictor.FirstCrossingX(predicted, -1.5);
    ASSERT_TRUE(predicted_crossing.has_value()) << shot;
    const double error = (predicted_crossing->state.p - crossing->state.p).norm();
    EXPECT_LT(error, 0.025) << shot;
    largest = std::max(largest, error);
    EXPECT_NEAR(predicted_crossing->t, crossing->t, 0.005) << shot;
  }
  RecordProperty("largest_crossing_error_mm", std::to_string(1e3 * largest));
}

TEST(BallTracker, GatesAnOutlierAndRestartsAfterARacketHit) {
  const physics::PhysicsParams physics;
  const physics::BallPredictor predictor(physics);
  core::Rng rng(3);
  physics::BallState start;
  start.p = {-1.0, 0.1, 0.25};
  start.v = {-4.0, 0.0, 1.0};
  physics::Trajectory incoming;
  predictor.Predict(start, 0.0, 0.1, 0.001, incoming);
  BallTracker tracker(physics, BallTrackerSettings{});
  int k = 0;
  for (; k * kPeriod <= 0.1 + 1e-12; ++k) {
    Eigen::Vector3d z = Noisy(predictor.StateAt(incoming, k * kPeriod)->p, rng);
    if (k == 12) z += Eigen::Vector3d(0.0, 0.05, 0.0);  // a wrong triangulation, 5 cm off
    const TrackUpdate u = tracker.Update(k * kPeriod, z, kR);
    if (k == 12) {
      EXPECT_EQ(u, TrackUpdate::kGated);
    }
  }
  EXPECT_EQ(tracker.count(TrackUpdate::kGated), 1u);
  // The racket sends it back at 0.1 s: the prediction goes on away from it; two measurements
  // are refused, the third restarts the track, which then converges on the new flight.
  physics::BallState hit = *predictor.StateAt(incoming, 0.1);
  hit.v = {6.0, 0.5, 2.0};
  physics::Trajectory outgoing;
  predictor.Predict(hit, 0.1, 0.3, 0.001, outgoing);
  std::vector<TrackUpdate> after;
  for (; k * kPeriod <= 0.3; ++k) {
    const physics::BallState s = *predictor.StateAt(outgoing, k * kPeriod);
    after.push_back(tracker.Update(k * kPeriod, Noisy(s.p, rng), kR));
  }
  ASSERT_GE(after.size(), 20u);
  EXPECT_EQ(after[0], TrackUpdate::kGated);
  EXPECT_EQ(after[1], TrackUpdate::kGated);
  EXPECT_EQ(after[2], TrackUpdate::kRestarted);
  for (std::size_t i = 3; i < after.size(); ++i)
    EXPECT_EQ(after[i], TrackUpdate::kUpdated) << i;
  const physics::BallState s = *predictor.StateAt(outgoing, tracker.state().t);
  EXPECT_LT((tracker.state().v - s.v).norm(), 0.15);
}

TEST(BallTracker, LosesABallItNoLongerSeesAndIgnoresStaleMeasurements) {
  const physics::PhysicsParams physics;
  BallTracker tracker(physics, BallTrackerSettings{});
  EXPECT_EQ(tracker.Status(0.0), TrackStatus::kNone);
  TrackedBall ball;
  EXPECT_FALSE(tracker.StateAt(0.0, ball));
  EXPECT_EQ(tracker.Update(0.0, {0.0, 0.0, 0.3}, kR), TrackUpdate::kStarted);
  EXPECT_EQ(tracker.Update(0.005, {-0.02, 0.0, 0.3}, kR), TrackUpdate::kUpdated);
  EXPECT_EQ(tracker.Update(0.004, {-0.02, 0.0, 0.3}, kR), TrackUpdate::kStale);
  EXPECT_EQ(tracker.Status(0.1), TrackStatus::kTracking);
  EXPECT_EQ(tracker.Status(0.2), TrackStatus::kLost);
  // A prediction ahead leaves the track as it was and has a larger position covariance (the
  // velocity's may shrink: drag pulls velocities together).
  ASSERT_TRUE(tracker.StateAt(0.05, ball));
  EXPECT_EQ(tracker.state().t, 0.005);
  const double ahead = ball.covariance.topLeftCorner<3, 3>().trace();
  const double now = tracker.state().covariance.topLeftCorner<3, 3>().trace();
  EXPECT_GT(ahead, now);
  EXPECT_EQ(tracker.Update(0.3, {1.0, 0.0, 0.3}, kR), TrackUpdate::kStarted);
  EXPECT_EQ(tracker.state().p, Eigen::Vector3d(1.0, 0.0, 0.3));
}

// A second tracker restored from a snapshot predicts as the first does, bit for bit (the spin
// comes along: the Magnus force bends the prediction), and says the same status.
TEST(BallTracker, ARestoredSnapshotPredictsAsTheOriginal) {
  const physics::PhysicsParams physics;
  const physics::BallPredictor predictor(physics);
  core::Rng rng(5);
  const physics::BallState start = Shot(predictor, rng);
  physics::Trajectory truth;
  predictor.Predict(start, 0.0, 0.2, 0.001, truth);
  BallTracker tracker(physics, BallTrackerSettings{});
  tracker.SetSpin(start.w);
  for (int k = 0; k <= 20; ++k)
    tracker.Update(k * kPeriod, Noisy(predictor.StateAt(truth, k * kPeriod)->p, rng), kR);
  BallTracker copy(physics, BallTrackerSettings{});
  EXPECT_EQ(copy.Status(0.1), TrackStatus::kNone);
  copy.Restore(tracker.Snapshot());
  EXPECT_EQ(copy.Status(0.1), TrackStatus::kTracking);
  EXPECT_EQ(copy.Status(0.3), TrackStatus::kLost);
  EXPECT_EQ(copy.track_length(), 21u);
  TrackedBall a, b;
  ASSERT_TRUE(tracker.StateAt(0.25, a));
  ASSERT_TRUE(copy.StateAt(0.25, b));
  EXPECT_EQ(a.p, b.p);
  EXPECT_EQ(a.v, b.v);
  EXPECT_EQ(a.covariance, b.covariance);
  // Without the spin the prediction 150 ms ahead is elsewhere.
  TrackSnapshot spinless = tracker.Snapshot();
  spinless.spin.setZero();
  copy.Restore(spinless);
  ASSERT_TRUE(copy.StateAt(0.25, b));
  EXPECT_GT((a.p - b.p).norm(), 1e-3);
  // Restoring does not allocate.
  const TrackSnapshot snapshot = tracker.Snapshot();
  const std::uint64_t before = test::AllocationCount();
  copy.Restore(snapshot);
  EXPECT_EQ(test::AllocationCount(), before);
}

TEST(BallTracker, AnUpdateDoesNotAllocate) {
  const physics::PhysicsParams physics;
  const physics::BallPredictor predictor(physics);
  core::Rng rng(4);
  const physics::BallState start = Shot(predictor, rng);
  physics::Trajectory truth;
  predictor.Predict(start, 0.0, 0.4, 0.001, truth);
  std::vector<Eigen::Vector3d> z;
  for (int k = 0; k * kPeriod <= truth.last.t; ++k)
    z.push_back(Noisy(predictor.StateAt(truth, k * kPeriod)->p, rng));
  BallTracker tracker(physics, BallTrackerSettings{});
  tracker.SetSpin(start.w);
  tracker.Update(0.0, z[0], kR);
  TrackedBall ahead;
  const std::uint64_t before = test::AllocationCount();
  for (std::size_t k = 1; k < z.size(); ++k) {
    tracker.Update(static_cast<double>(k) * kPeriod, z[k], kR);
    tracker.StateAt(static_cast<double>(k) * kPeriod + 0.01, ahead);
  }
  EXPECT_EQ(test::AllocationCount(), before);
}

}  // namespace
}  // namespace ace::perception
