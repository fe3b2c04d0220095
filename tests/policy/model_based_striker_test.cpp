// The model-based striker: its quintics, waiting at the ready pose, reaching the hitting state
// through the step planner, and playing the simulator's shots through the sensors.
#include "ace/policy/model_based_striker.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "ace/policy/striker_controller.hpp"
#include "sim_test_config.hpp"
#include "test_scale.hpp"

namespace ace::test {
namespace {

using policy::ModelBasedStriker;
using sim::Quintic;

TEST(Quintic, MeetsItsSixConditions) {
  const Quintic p = Quintic::Between(0.3, -1.2, 4.0, -0.5, 2.5, -3.0, 0.21);
  double q = 0.0, qd = 0.0, qdd = 0.0;
  p.At(0.0, q, qd, qdd);
  EXPECT_NEAR(q, 0.3, 1e-12);
  EXPECT_NEAR(qd, -1.2, 1e-12);
  EXPECT_NEAR(qdd, 4.0, 1e-12);
  p.At(0.21, q, qd, qdd);
  EXPECT_NEAR(q, -0.5, 1e-12);
  EXPECT_NEAR(qd, 2.5, 1e-11);
  EXPECT_NEAR(qdd, -3.0, 1e-9);
  p.At(1.0, q, qd, qdd);  // clamped to the end
  EXPECT_NEAR(q, -0.5, 1e-12);
}

struct StrikerFixture {
  SimTestConfig c = LoadSimTestConfig();
  sim::Simulator simulator{c.physics, c.dynamics, c.limits, c.sensors, c.sim};
  sim::World& world = simulator.world();
  control::StepPlanner planner{world.limits(), control::kPolicyHorizonSegments, world.period(),
                               world.collision(), world.robot_config().collision_margin};
  sim::HitPlanner hits{world};
  const std::vector<double>& ready = world.robot_config().ready;
  ModelBasedStriker striker{hits, planner, ready, policy::StrikerConfig{}};

  std::vector<sim::InitialState> Shots(std::size_t n, std::uint64_t seed_value) const {
    return SampleShots(c, world.predictor(), n, seed_value);
  }
};

TEST(ModelBasedStriker, WaitsAtTheReadyPoseWithoutABall) {
  StrikerFixture f;
  const std::size_t n = f.ready.size();
  std::vector<control::JointSample> start(n);
  for (std::size_t j = 0; j < n; ++j)
    start[j] = {f.ready[j], 0.0, 0.0};
  std::vector<double> action(2 * n);
  f.striker.Act(0.0, start, action);
  ASSERT_EQ(f.planner.Plan(start, action), control::StepStatus::kOk);
  for (std::size_t j = 0; j < n; ++j) {
    const control::JointSample& end = f.planner.terminal()[j];
    EXPECT_NEAR(end.q, f.ready[j], 1e-6) << j;
    EXPECT_NEAR(end.qd, 0.0, 1e-6) << j;
  }
  EXPECT_EQ(f.striker.phase(0.0), policy::StrikerPhase::kReady);
  EXPECT_EQ(f.striker.refused_inverses(), 0u);
}

// A new episode forgets the last one's plan: the striker is at the ready pose again.
TEST(ModelBasedStriker, ResetForgetsThePlan) {
  StrikerFixture f;
  bool planned = false;
  for (const sim::InitialState& initial : f.Shots(10, 3)) {
    if (f.striker.Observe(0.0, initial.shot.State(), 0.0) == sim::HitPlanStatus::kPlanned) {
      planned = true;
      break;
    }
  }
  ASSERT_TRUE(planned);
  ASSERT_TRUE(f.striker.has_hit());
  const double t = f.striker.hit().t_hit - 0.1;
  EXPECT_EQ(f.striker.phase(t), policy::StrikerPhase::kSwing);
  f.striker.Reset();
  EXPECT_FALSE(f.striker.has_hit());
  EXPECT_EQ(f.striker.phase(t), policy::StrikerPhase::kReady);
  // And a ball flying away plans nothing.
  physics::BallState away;
  away.p = {-1.0, 0.0, 1.0};
  away.v = {5.0, 0.0, 1.0};
  EXPECT_FALSE(f.striker.Observe(0.0, away, 0.0).has_value());
}

// With the true ball and the plans executed exactly, the commanded joints arrive at the hitting
// state when the ball arrives at the strike plane. A refused plan (its reset too close to the
// table, say) leaves the previous one running, as in the controller.
TEST(ModelBasedStriker, BringsTheJointsToTheHittingStateThroughThePlanner) {
  StrikerFixture f;
  const std::size_t n = f.ready.size();
  const physics::BallPredictor& predictor = f.world.predictor();
  const double period = f.planner.period();
  constexpr int kEvery = 8;
  int reached = 0;
  int planned = 0;
  for (const sim::InitialState& initial : f.Shots(20 / kSweepDivisor, 3)) {
    ModelBasedStriker striker(f.hits, f.planner, f.ready, policy::StrikerConfig{});
    physics::Trajectory truth;
    predictor.Predict(initial.shot.State(), 0.0, 2.0, period, truth);
    std::vector<control::JointSample> state(n);
    for (std::size_t j = 0; j < n; ++j)
      state[j] = {f.ready[j], 0.0, 0.0};
    std::vector<double> action(2 * n);
    bool at_hit = false;
    double position_error = 0.0;  // of the racket at the hit [m]
    double velocity_error = 0.0;  // [m/s]
    int used = 0;                 // samples of the accepted plan executed before this step
    for (int step = 0; !at_hit && step * kEvery * period < 1.5; ++step) {
      const double t = step * kEvery * period;
      const auto k = static_cast<std::size_t>(step * kEvery);
      if (k < truth.samples.size() && truth.samples[k].state.v.x() < 0.0) {
        striker.Observe(t, truth.samples[k].state, initial.skill.y_desired);
      }
      striker.Act(t, state, action);
      if (f.planner.Plan(state, action) == control::StepStatus::kOk) used = 0;
      if (used + kEvery > control::kPolicyHorizonSegments) break;  // no plan left to run
      if (striker.has_hit() && striker.hit().t_hit >= t &&
          striker.hit().t_hit < t + kEvery * period) {
        at_hit = true;
        // The commanded state at the sample nearest the hit, against the plan.
        const int at = static_cast<int>(std::lround((striker.hit().t_hit - t) / period));
        robot::JointVector q(static_cast<Eigen::Index>(n)), qd(static_cast<Eigen::Index>(n));
        for (std::size_t j = 0; j < n; ++j) {
          const control::JointSample& s =
              at == 0 ? state[j] : f.planner.setpoint(used + at, static_cast<int>(j));
          q(static_cast<Eigen::Index>(j)) = s.q;
          qd(static_cast<Eigen::Index>(j)) = s.qd;
        }
        const double dt = striker.hit().t_hit - (t + at * period);  // off the grid
        const robot::Twist twist = f.world.kinematics().RacketTwist(q, qd);
        const Eigen::Vector3d p =
            f.world.kinematics().RacketPose(q).translation() + dt * twist.linear;
        position_error = (p - striker.hit().racket.translation()).norm();
        velocity_error =
            (twist.linear - striker.hit().stroke.racket_speed * striker.hit().stroke.normal).norm();
      }
      used += kEvery;
      for (std::size_t j = 0; j < n; ++j)
        state[j] = f.planner.setpoint(used, static_cast<int>(j));
    }
    if (!at_hit) continue;
    ++planned;
    reached += position_error < 0.01 && velocity_error < 0.2;
  }
  // Measured: 10 shots reach the hit, 8 within 1 cm and 0.2 m/s (with a 0.3 s swing, fewer
  // than half: the limits need the longer swing). The two others (4 and 35 cm off) are hits at
  // the strike window's far edge, a fast ball still rising there: the joints do not get there
  // from the ready pose in time, and the closed loop's re-planning (below) does what it can.
  // The sanitizer build plays the first shots only (test_scale.hpp), with the same rule.
  EXPECT_GE(planned, kSweepDivisor == 1 ? 5 : 0);
  EXPECT_GE(reached, planned * 3 / 4);
}

TEST(StrikerController, HitsTheSimulatorsBallsThroughTheSensorsAndTheStepPlanner) {
  StrikerFixture f;
  policy::StrikerController controller(f.world, f.c.physics, perception::BallTrackerSettings{},
                                       f.c.sensors.ball_position.noise_std, policy::StrikerConfig{},
                                       8);
  int hits = 0, returned = 0, collisions = 0, episodes = 0;
  for (const sim::InitialState& initial : f.Shots(40 / kSweepDivisor, 3)) {
    const sim::EpisodeResult r = f.simulator.RunEpisode(initial, controller, &controller);
    ++episodes;
    hits += r.hit.has_value();
    returned += r.outcome == sim::Outcome::kHitReturned;
    collisions += r.end == sim::EpisodeEnd::kCollision;
  }
  // Measured: 25 hits, 20 returned (the scripted robot, from the truth and without the limits:
  // 26 and 25); before the strike window and the aimed heading 16 and 14; docs/policy.md.
  if (kSweepDivisor == 1) {  // the sanitizer build plays 4 shots: the safety checks only
    EXPECT_GE(hits, 22);
    EXPECT_GE(returned, 17);
  }
  EXPECT_EQ(collisions, 0);
  const policy::StrikerControllerCounts& counts = controller.counts();
  EXPECT_EQ(counts.plans[static_cast<int>(control::StepStatus::kLimitViolation)], 0u);
  EXPECT_EQ(counts.plans[static_cast<int>(control::StepStatus::kQpFailed)], 0u);
  EXPECT_EQ(counts.plans[static_cast<int>(control::StepStatus::kInvalidAction)], 0u);
  EXPECT_GT(counts.hit_plans[static_cast<int>(sim::HitPlanStatus::kPlanned)], 0u);
  EXPECT_EQ(controller.striker().refused_inverses(), 0u);
}

}  // namespace
}  // namespace ace::test
