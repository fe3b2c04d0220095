// The hit planner (the scripted robot's and the striker's) and the stroke search it uses: a
// hinted search lands where the full one does, the ball leaves the face heading for the target
// and lands beside it, the hitting point is the highest in the strike window, the joints'
// velocities are checked and weighed by their limits, and a ball past its bounce is planned for
// when the caller says so.
#include "ace/sim/hit_planner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include <Eigen/QR>

#include "sim_test_config.hpp"
#include "test_scale.hpp"

namespace ace::test {
namespace {

struct HitFixture {
  SimTestConfig c = LoadSimTestConfig();
  sim::Simulator simulator{c.physics, c.dynamics, c.limits, c.sensors, c.sim};
  sim::World& world = simulator.world();
  sim::HitPlanner planner{world};
  const std::vector<double>& ready = world.robot_config().ready;
  robot::JointVector seed =
      Eigen::Map<const robot::JointVector>(ready.data(), static_cast<Eigen::Index>(ready.size()));

  std::vector<sim::InitialState> Shots(std::size_t n, std::uint64_t seed_value) const {
    return SampleShots(c, world.predictor(), n, seed_value);
  }
  // The first contact after the stroke when it is the far half's table.
  std::optional<Eigen::Vector3d> Landing(const sim::Stroke& stroke) const {
    physics::BallState state = stroke.after;
    double t = 0.0;
    std::optional<physics::ContactEvent> contact;
    world.predictor().AdvanceToContact(state, t, 2.0, contact);
    if (!contact || contact->surface != physics::ContactSurface::kTable || contact->p.x() < 0.0)
      return std::nullopt;
    return contact->p;
  }
  // The time of the first contact in `flight` after t (infinity: none).
  static double NextContact(const physics::Trajectory& flight, double t) {
    for (const physics::ContactEvent& e : flight.events)
      if (e.t > t + 1e-6) return e.t;
    return std::numeric_limits<double>::infinity();
  }
  // |x| of that contact, NaN without one.
  double LandingDepth(const sim::Stroke& stroke) const {
    const auto p = Landing(stroke);
    return p ? p->x() : std::nan("");
  }
};

TEST(StrikeSolver, TheBallLeavesTheFaceHeadingForTheTargetAndLandsBesideIt) {
  HitFixture f;
  std::vector<double> side;  // |landing y - y_desired| [m]
  // The sanitizer build plays a tenth of the shots (test_scale.hpp).
  for (const sim::InitialState& initial : f.Shots(40 / kSweepDivisor, 5)) {
    sim::HitPlan plan;
    sim::HitRequest request;
    request.target.landing = {0.9, initial.skill.y_desired};
    request.target.face_tilt = 0.17;
    if (f.planner.Plan(initial.shot.State(), 0.0, request, f.seed, plan) !=
        sim::HitPlanStatus::kPlanned) {
      continue;
    }
    const sim::Stroke& stroke = plan.stroke;
    const Eigen::Vector2d aim = (request.target.landing - stroke.after.p.head<2>()).normalized();
    const Eigen::Vector2d heading = stroke.after.v.head<2>().normalized();
    // The ball's heading, not the normal's, points at the target (to the secant's 1 mrad).
    EXPECT_LT(std::abs(aim.x() * heading.y() - aim.y() * heading.x()), 2e-3);
    const auto landing = f.Landing(stroke);
    ASSERT_TRUE(landing.has_value());
    EXPECT_NEAR(landing->x(), 0.9, sim::StrikeSolver::kLandingCheck);
    side.push_back(std::abs(landing->y() - initial.skill.y_desired));
  }
  ASSERT_GE(side.size(), static_cast<std::size_t>(20 / kSweepDivisor));
  // Only the flight's own curve (the spin's Magnus force, not corrected for) is left. Measured
  // with 200 shots instead of 40 (158 plans): median 6.6 cm, 90th percentile 20 cm, at most
  // 31 cm.
  std::sort(side.begin(), side.end());
  EXPECT_LT(side[side.size() / 2], 0.1);
  EXPECT_LT(side.back(), 0.35);
}

TEST(HitPlanner, MeetsTheBallWhereItIsHighestInTheStrikeWindow) {
  HitFixture f;
  int checked = 0, apex = 0;
  for (const sim::InitialState& initial : f.Shots(30 / kSweepDivisor, 3)) {
    sim::HitRequest request;
    request.target.landing = {0.9, 0.0};
    sim::HitPlan plan;
    if (f.planner.Plan(initial.shot.State(), 0.0, request, f.seed, plan) !=
        sim::HitPlanStatus::kPlanned) {
      continue;
    }
    // The ball at the hit: inside the window, no lower than anywhere else in it between the
    // bounce and the next contact.
    physics::Trajectory flight;
    f.world.predictor().Predict(initial.shot.State(), 0.0, 3.0, 0.001, flight);
    const auto at = f.world.predictor().StateAt(flight, plan.t_hit);
    ASSERT_TRUE(at.has_value());
    EXPECT_LE(at->p.x(), request.window.near + 1e-6);
    EXPECT_GE(at->p.x(), request.window.far - 1e-6);
    const double t_next = HitFixture::NextContact(flight, plan.t_bounce);
    for (const physics::TrajectorySample& s : flight.samples) {
      if (s.t <= plan.t_bounce || s.t >= t_next) continue;
      if (s.state.p.x() > request.window.near || s.state.p.x() < request.window.far) continue;
      EXPECT_LE(s.state.p.z(), at->p.z() + 1e-4) << s.t << " vs the hit at " << plan.t_hit;
    }
    apex += std::abs(at->v.z()) < 0.05;
    ++checked;
  }
  EXPECT_GE(checked, 15 / kSweepDivisor);
  // Some at their apex, the others where they enter or leave the window.
  EXPECT_GE(apex, kSweepDivisor == 1 ? 1 : 0);
  // A fixed plane (near == far), at the window's edges too: every ball that crosses it between
  // its bounce and its next contact has a hitting point there, exactly on the plane.
  for (const double x : {-1.5, -1.3, -2.1}) {
    sim::HitRequest plane;
    plane.window = {x, x};
    plane.target.landing = {0.9, 0.0};
    int crossings = 0, planned = 0;
    for (const sim::InitialState& initial : f.Shots(20 / kSweepDivisor, 3)) {
      physics::Trajectory flight;
      f.world.predictor().Predict(initial.shot.State(), 0.0, 3.0, 0.001, flight);
      const auto bounce = f.world.predictor().Landing(flight, physics::TableHalf::kRobot);
      const auto crossing = f.world.predictor().FirstCrossingX(flight, x);
      const bool crosses = bounce && crossing && crossing->t > bounce->t &&
                           crossing->t < HitFixture::NextContact(flight, bounce->t);
      sim::HitPlan plan;
      const sim::HitPlanStatus status =
          f.planner.Plan(initial.shot.State(), 0.0, plane, f.seed, plan);
      EXPECT_EQ(status != sim::HitPlanStatus::kNoCrossing, crosses) << x;
      crossings += crosses;
      if (status == sim::HitPlanStatus::kPlanned) {
        EXPECT_NEAR(f.world.predictor().StateAt(flight, plan.t_hit)->p.x(), x, 1e-4);
        ++planned;
      }
    }
    EXPECT_GE(crossings, 10 / kSweepDivisor) << x;
    EXPECT_GE(planned, 3 / kSweepDivisor) << x;
  }
}

TEST(StrikeSolver, TheQuickSearchLandsAtTheTargetDepthAsTheFullSearchDoes) {
  HitFixture f;
  sim::StrikeSolver solver(f.world.predictor(), f.world.racket_model());
  sim::StrikeTarget target;
  target.landing = {0.9, 0.2};
  target.face_tilt = 0.17;
  int solved = 0;
  for (const sim::InitialState& initial : f.Shots(30, 5)) {
    physics::Trajectory flight;
    f.world.predictor().Predict(initial.shot.State(), 0.0, 2.0, 0.002, flight);
    const auto crossing = f.world.predictor().FirstCrossingX(flight, -1.5);
    if (!crossing) continue;
    const auto full = solver.Solve(crossing->state, physics::TableHalf::kRobot, target);
    if (!full) continue;
    ++solved;
    EXPECT_NEAR(f.LandingDepth(*full), 0.9, 1e-3);
    const auto quick =
        solver.SolveQuickly(crossing->state, physics::TableHalf::kRobot, target, nullptr);
    ASSERT_TRUE(quick.has_value());
    EXPECT_NEAR(f.LandingDepth(*quick), 0.9, 1e-3);
    // The next step's estimate: 1 cm and 5 cm/s off. Near hints and one 4 m/s off all land.
    physics::BallState next = crossing->state;
    next.p += Eigen::Vector3d(0.01, -0.01, 0.005);
    next.v += Eigen::Vector3d(0.05, 0.0, -0.05);
    for (const double off : {0.0, 0.1, -4.0}) {
      sim::Stroke hint = *full;
      hint.racket_speed += off;
      const auto hinted = solver.SolveQuickly(next, physics::TableHalf::kRobot, target, &hint);
      ASSERT_TRUE(hinted.has_value()) << off;
      EXPECT_NEAR(f.LandingDepth(*hinted), 0.9, 1e-3) << off;
      // A near hint is enough by itself; the far one may walk its bracket or search again.
      if (off != -4.0) {
        EXPECT_TRUE(solver.used_hint()) << off;
      }
    }
  }
  EXPECT_GE(solved, 10);
}

TEST(HitPlanner, WeighsTheJointsByTheirVelocityLimitsAndRefusesTooFastStrokes) {
  HitFixture f;
  sim::HitRequest request;
  request.target.landing = {0.9, 0.0};
  request.target.face_tilt = 0.17;
  int planned = 0;
  int too_fast = 0;
  double weighted_total = 0.0;
  double plain_total = 0.0;
  for (const sim::InitialState& initial : f.Shots(30, 3)) {
    sim::HitPlan plan;
    request.max_velocity_fraction = std::numeric_limits<double>::infinity();
    if (f.planner.Plan(initial.shot.State(), 0.0, request, f.seed, plan) !=
        sim::HitPlanStatus::kPlanned) {
      continue;
    }
    ++planned;
    // The plan's joint velocities give the racket the stroke's velocity.
    const robot::Twist twist = f.world.kinematics().RacketTwist(plan.q, plan.qd);
    EXPECT_LT((twist.linear - plan.stroke.racket_speed * plan.stroke.normal).norm(), 1e-6);
    EXPECT_LT(twist.angular.norm(), 1e-6);
    // Weighed by the limits: no more of them used (sum of squares) than the plain minimum norm.
    Eigen::Matrix<double, 6, 1> wanted;
    wanted << plan.stroke.racket_speed * plan.stroke.normal, Eigen::Vector3d::Zero();
    const robot::JointVector plain =
        f.world.kinematics().Jacobian(plan.q).completeOrthogonalDecomposition().solve(wanted);
    double weighted_sum = 0.0;
    double plain_sum = 0.0;
    for (std::size_t j = 0; j < f.c.limits.size(); ++j) {
      const double v = f.c.limits.joints[j].velocity;
      weighted_sum += std::pow(plan.qd(static_cast<Eigen::Index>(j)) / v, 2);
      plain_sum += std::pow(plain(static_cast<Eigen::Index>(j)) / v, 2);
    }
    EXPECT_LE(weighted_sum, plain_sum * (1.0 + 1e-9));
    weighted_total += weighted_sum;
    plain_total += plain_sum;
    double fraction = 0.0;
    for (std::size_t j = 0; j < f.c.limits.size(); ++j) {
      fraction = std::max(fraction, std::abs(plan.qd(static_cast<Eigen::Index>(j))) /
                                        f.c.limits.joints[j].velocity);
    }
    request.max_velocity_fraction = 0.999 * fraction;
    sim::HitPlan refused = plan;
    refused.t_hit = -1.0;
    EXPECT_EQ(f.planner.Plan(initial.shot.State(), 0.0, request, f.seed, refused),
              sim::HitPlanStatus::kTooFast);
    EXPECT_EQ(refused.t_hit, -1.0);  // unchanged
    ASSERT_TRUE(f.planner.last_stroke().has_value());
    too_fast += fraction > 0.8;
  }
  EXPECT_GE(planned, 10);
  EXPECT_LT(too_fast, planned);
  EXPECT_LT(weighted_total, 0.8 * plain_total);  // measured 0.66: the rails carry less
}

TEST(HitPlanner, PlansForABallPastItsBounceWhenTold) {
  HitFixture f;
  sim::HitRequest request;
  request.target.landing = {0.9, 0.0};
  int checked = 0;
  for (const sim::InitialState& initial : f.Shots(30, 3)) {
    sim::HitPlan before;
    if (f.planner.Plan(initial.shot.State(), 0.0, request, f.seed, before) !=
        sim::HitPlanStatus::kPlanned) {
      continue;
    }
    // The ball 10 ms after its bounce.
    physics::Trajectory flight;
    f.world.predictor().Predict(initial.shot.State(), 0.0, 2.0, 0.001, flight);
    const double t = before.t_bounce + 0.01;
    const auto after = f.world.predictor().StateAt(flight, t);
    ASSERT_TRUE(after.has_value());
    sim::HitPlan plan;
    // Untold, the planner looks for a bounce in the prediction: a second one on the robot's
    // half (a short ball) or none.
    const sim::HitPlanStatus untold = f.planner.Plan(*after, t, request, before.q, plan);
    if (untold == sim::HitPlanStatus::kPlanned) {
      EXPECT_GT(plan.t_bounce, t);
    } else {
      EXPECT_EQ(untold, sim::HitPlanStatus::kNoCrossing);
    }
    request.bounced_at = before.t_bounce;
    ASSERT_EQ(f.planner.Plan(*after, t, request, before.q, plan), sim::HitPlanStatus::kPlanned);
    request.bounced_at = std::numeric_limits<double>::quiet_NaN();
    EXPECT_NEAR(plan.t_hit, before.t_hit, 2e-3);
    EXPECT_LT((plan.racket.translation() - before.racket.translation()).norm(), 2e-3);
    ++checked;
  }
  EXPECT_GE(checked, 10);
}

}  // namespace
}  // namespace ace::test
