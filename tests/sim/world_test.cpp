// The simulated court: racket contacts located in continuous time against a held and a moving
// racket, the disc's edge, the ball's flight and bounces as the predictor has them, the
// perturbation after bounces, the collision check and the configuration's errors.
#include "ace/sim/world.hpp"

#include <cmath>
#include <optional>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "ace/physics/contact.hpp"
#include "sim_test_config.hpp"

namespace ace::test {
namespace {

using physics::BallState;
using physics::ContactEvent;
using physics::ContactSurface;
using robot::JointCommand;

// No gravity, drag or Magnus force: the ball flies straight at constant velocity.
const std::vector<std::string> kStraightFlight = {"physics.g=[0, 0, 0]", "physics.ball.c_d=0",
                                                  "physics.ball.c_m_a=0", "physics.ball.c_m_b=0"};

sim::World MakeWorld(const SimTestConfig& c, std::uint64_t seed = 1) {
  return sim::World(c.physics, c.dynamics, c.limits, c.sim.robot, c.sensors.table_perturbation,
                    core::Rng(seed));
}

robot::JointVector Ready(const SimTestConfig& c) {
  return Eigen::Map<const robot::JointVector>(c.sim.robot.ready.data(),
                                              static_cast<Eigen::Index>(c.sim.robot.ready.size()));
}

std::vector<JointCommand> Hold(const robot::JointVector& q) {
  std::vector<JointCommand> commands;
  for (Eigen::Index i = 0; i < q.size(); ++i)
    commands.push_back({q(i), 0.0});
  return commands;
}

// Steps with `commands` until a racket contact or `steps` steps.
std::optional<ContactEvent> StepUntilRacket(sim::World& world,
                                            const std::vector<JointCommand>& commands, int steps) {
  for (int k = 0; k < steps; ++k) {
    for (const ContactEvent& contact : world.Step(commands).contacts) {
      if (contact.surface == ContactSurface::kRacket) return contact;
    }
  }
  return std::nullopt;
}

TEST(World, HeldRacketIsHitAtTheExactTimeWithTheContactModelsOutcome) {
  const SimTestConfig c = LoadSimTestConfig(kStraightFlight);
  sim::World world = MakeWorld(c);
  const robot::JointVector q = Ready(c);
  world.Reset(0.0, {}, q);
  const Eigen::Isometry3d racket = world.robot().racket;
  const Eigen::Vector3d n = racket.linear().col(2);
  // 0.5 m in front of the face centre at 5 m/s: the ball's surface meets the face (half the
  // blade's thickness from the centre plane) after (0.5 - r - thickness/2) / 5 s.
  const BallState ball{racket.translation() + 0.5 * n, -5.0 * n, Eigen::Vector3d(3.0, -40.0, 7.0)};
  world.Reset(0.0, ball, q);
  const auto hit = StepUntilRacket(world, Hold(q), 200);
  ASSERT_TRUE(hit.has_value());
  const double expected_t =
      (0.5 - c.physics.ball.radius - 0.5 * c.sim.robot.racket.thickness) / 5.0;
  EXPECT_NEAR(hit->t, expected_t, 1e-9);
  EXPECT_NEAR((hit->p - racket.translation()).dot(n),
              c.physics.ball.radius + 0.5 * c.sim.robot.racket.thickness, 1e-8);

  physics::RacketPose pose;
  pose.rotation = racket.linear();
  const physics::ContactOutcome expected =
      physics::RacketContact(hit->v_in, hit->w_in, pose, c.physics.ball, c.physics.racket);
  EXPECT_LT((hit->v - expected.v).norm(), 1e-9);
  EXPECT_LT((hit->w - expected.w).norm(), 1e-9);
  EXPECT_GT(hit->v.dot(n), 0.0);  // it leaves the face
  // The world goes on from the contact with the new state.
  EXPECT_GT((world.ball().p - racket.translation()).dot(n),
            c.physics.ball.radius + 0.5 * c.sim.robot.racket.thickness);
}

TEST(World, BallBesideTheDiscPassesAndOneInsideItsRimIsHit) {
  const SimTestConfig c = LoadSimTestConfig(kStraightFlight);
  sim::World world = MakeWorld(c);
  const robot::JointVector q = Ready(c);
  const Eigen::Isometry3d racket = world.robot().racket;
  const Eigen::Vector3d n = racket.linear().col(2);
  const Eigen::Vector3d tangent = racket.linear().col(1);
  const double radius = c.sim.robot.racket.radius;
  for (const double offset : {radius + 0.005, radius - 0.005}) {
    const BallState ball{racket.translation() + 0.5 * n + offset * tangent, -5.0 * n,
                         Eigen::Vector3d::Zero()};
    world.Reset(0.0, ball, q);
    const auto hit = StepUntilRacket(world, Hold(q), 300);
    EXPECT_EQ(hit.has_value(), offset < radius) << "offset " << offset;
  }
}

TEST(World, MovingRacketIsMetWhereTheRailHasCarriedItAndAddsItsSpeed) {
  const SimTestConfig c = LoadSimTestConfig(kStraightFlight);
  sim::World world = MakeWorld(c);
  const robot::JointVector q = Ready(c);
  world.Reset(0.0, {}, q);
  const Eigen::Isometry3d racket = world.robot().racket;
  ASSERT_GT(racket.linear().col(2).x(), 0.999);  // the ready pose faces +x
  // rail_x (joint 1, along world x) ramps at 1 m/s towards the ball, which flies at -8 m/s.
  const double rail_speed = 1.0;
  const BallState ball{racket.translation() + Eigen::Vector3d(1.2, 0.0, 0.0),
                       Eigen::Vector3d(-8.0, 0.0, 0.0), Eigen::Vector3d::Zero()};
  world.Reset(0.0, ball, q);
  std::vector<double> rail = {world.robot().q(1)};  // at each step boundary
  std::optional<ContactEvent> hit;
  for (int k = 0; k < 400 && !hit; ++k) {
    std::vector<JointCommand> commands = Hold(q);
    commands[1] = {q(1) + rail_speed * world.time(), rail_speed};
    for (const ContactEvent& contact : world.Step(commands).contacts) {
      if (contact.surface == ContactSurface::kRacket) hit = contact;
    }
    rail.push_back(world.robot().q(1));
  }
  ASSERT_TRUE(hit.has_value());
  // The rail's position and speed at the contact from the recorded step boundaries (linear
  // interpolation and a finite difference: within micrometres for this smooth motion).
  const double period = world.period();
  const auto k = static_cast<std::size_t>(hit->t / period);
  const double s = hit->t / period - static_cast<double>(k);
  const double rail_at = (1.0 - s) * rail[k] + s * rail[k + 1];
  const double rail_velocity = (rail[k + 1] - rail[k]) / period;
  ASSERT_GT(rail_velocity, 0.3);  // well under way
  const double face_x = racket.translation().x() + (rail_at - q(1));
  EXPECT_NEAR(hit->p.x() - face_x, c.physics.ball.radius + 0.5 * c.sim.robot.racket.thickness,
              1e-5);
  physics::RacketPose pose;
  pose.rotation = racket.linear();
  pose.velocity = Eigen::Vector3d(rail_velocity, 0.0, 0.0);
  const physics::ContactOutcome expected =
      physics::RacketContact(hit->v_in, hit->w_in, pose, c.physics.ball, c.physics.racket);
  EXPECT_NEAR(hit->v.x(), expected.v.x(), 0.02);
  // Faster than off the held racket by about (1 + eps) v_racket.
  physics::RacketPose held;
  held.rotation = racket.linear();
  const double still =
      physics::RacketContact(hit->v_in, hit->w_in, held, c.physics.ball, c.physics.racket).v.x();
  EXPECT_GT(hit->v.x(), still + rail_velocity);
}

TEST(World, BallFliesAndBouncesAsThePredictorSaysWithoutPerturbation) {
  const SimTestConfig c =
      LoadSimTestConfig({"sim.table_perturbation.v_std=0", "sim.table_perturbation.w_std=0"});
  sim::World world = MakeWorld(c);
  // Bounces on the robot's half, then again, then falls off the end of the table.
  const BallState start{{-0.5, 0.3, 0.3}, {-1.0, 0.1, 0.0}, {0.0, -60.0, 5.0}};
  world.Reset(0.0, start, Ready(c));
  world.set_racket_enabled(false);
  const std::vector<JointCommand> hold = Hold(Ready(c));
  const physics::BallPredictor predictor(c.physics);
  BallState expected = start;
  double t = 0.0;
  std::vector<ContactEvent> expected_contacts;
  std::vector<ContactEvent> contacts;
  for (int k = 0; k < 3000 && world.ball_in_flight(); ++k) {
    for (const ContactEvent& contact : world.Step(hold).contacts)
      contacts.push_back(contact);
    predictor.Advance(expected, t, world.time(), &expected_contacts);
    EXPECT_LT((world.ball().p - expected.p).norm(), 1e-12) << "step " << k;
    EXPECT_LT((world.ball().v - expected.v).norm(), 1e-12) << "step " << k;
  }
  ASSERT_EQ(contacts.size(), expected_contacts.size());
  ASSERT_GE(contacts.size(), 2u);
  EXPECT_EQ(contacts[0].surface, ContactSurface::kTable);
  for (std::size_t i = 0; i < contacts.size(); ++i) {
    EXPECT_EQ(contacts[i].surface, expected_contacts[i].surface);
    EXPECT_NEAR(contacts[i].t, expected_contacts[i].t, 1e-12);
  }
}

TEST(World, TableBouncesArePerturbedReproduciblyBySeed) {
  const SimTestConfig c = LoadSimTestConfig();
  const BallState start{{-0.5, 0.3, 0.3}, {-1.0, 0.1, 0.0}, {0.0, -60.0, 5.0}};
  const auto first_bounce = [&](std::uint64_t seed) {
    sim::World world = MakeWorld(c, seed);
    world.Reset(0.0, start, Ready(c));
    const std::vector<JointCommand> hold = Hold(Ready(c));
    for (int k = 0; k < 500; ++k) {
      for (const ContactEvent& contact : world.Step(hold).contacts)
        if (contact.surface == ContactSurface::kTable) return contact;
    }
    ADD_FAILURE() << "no bounce";
    return ContactEvent{};
  };
  const ContactEvent a = first_bounce(7);
  const ContactEvent b = first_bounce(7);
  const ContactEvent other = first_bounce(8);
  ASSERT_EQ(a.surface, ContactSurface::kTable);
  EXPECT_EQ(a.v, b.v);
  EXPECT_EQ(a.w, b.w);
  EXPECT_NE(a.v, other.v);
  // The perturbation acts after the bounce model: the state before it is the same.
  EXPECT_EQ(a.v_in, other.v_in);
  const physics::TableContactOutcome model =
      physics::TableContact(a.v_in, a.w_in, c.physics.ball, c.physics.table);
  EXPECT_NE(a.v, model.v);
  EXPECT_LT((a.v - model.v).norm(), 10.0 * c.sensors.table_perturbation.v_std);
}

TEST(World, ReadyPoseIsFreeAndAPoseInsideTheTableCollides) {
  const SimTestConfig c = LoadSimTestConfig();
  const sim::World world = MakeWorld(c);
  EXPECT_FALSE(world.Collides(Ready(c)));
  robot::JointVector into_table(8);
  into_table << 0.0, 0.4, 0.0, 1.0, 1.4, 0.74, 0.0, 0.0;  // forearm 0.05 m into the table end
  EXPECT_TRUE(world.Collides(into_table));
  EXPECT_FALSE(world.Collides(Ready(c)));  // the answer is not stuck on the last pose
}

TEST(World, ReadyPoseMustNameTheRobotsJointsInOrder) {
  core::ConfigDocument doc = core::ConfigDocument::FromText(
      "robot:\n  urdf: x\n  collision: y\n  ready: {rail_x: 0.4, rail_y: 0.0}\n"
      "  racket: {radius: 0.08, thickness: 0.01}\n  collision_margin: 0.0\n",
      "test.yaml");
  SimTestConfig c = LoadSimTestConfig();
  c.sim.robot.ready_joints = {"rail_x", "rail_y"};
  c.sim.robot.ready = {0.4, 0.0};
  try {
    MakeWorld(c);
    FAIL() << "expected a ConfigError";
  } catch (const core::ConfigError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("sim.robot.ready"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("rail_y, rail_x, shoulder_pan"));
  }
  // The section's own errors name file, line and key.
  const sim::WorldRobotConfig parsed = sim::ParseWorldRobotConfig(doc.Root().Child("robot"));
  EXPECT_EQ(parsed.ready_joints, (std::vector<std::string>{"rail_x", "rail_y"}));
  core::ConfigDocument bad = core::ConfigDocument::FromText(
      "robot:\n  urdf: x\n  collision: y\n  ready: {rail_y: 0.0}\n"
      "  racket: {radius: -0.08, thickness: 0.01}\n  collision_margin: 0.0\n",
      "bad.yaml");
  EXPECT_THROW(
      {
        try {
          sim::ParseWorldRobotConfig(bad.Root().Child("robot"));
        } catch (const core::ConfigError& e) {
          EXPECT_THAT(e.what(), ::testing::HasSubstr("bad.yaml:5"));
          EXPECT_THAT(e.what(), ::testing::HasSubstr("robot.racket.radius"));
          throw;
        }
      },
      core::ConfigError);
}

}  // namespace
}  // namespace ace::test
