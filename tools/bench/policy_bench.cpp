// The policy step of the model-based striker on one core: Observe (the hit re-planned from the
// ball: prediction, stroke search, inverse kinematics, collision check of the pose), Act (each
// joint's reference pulled into its feasible region and through the mapper's inverse) and the
// step planner's Plan (QPs, limit checks, reset, collision check of plan and reset). Shots are
// drawn from the default distribution with a fixed seed; the ball is the true one at every
// step and the plans are executed exactly, every policy.period. One iteration is one policy
// step; the counters give the median and 99th percentile of each part's wall time.
#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "ace/core/random.hpp"
#include "ace/policy/model_based_striker.hpp"
#include "ace/sim/episode.hpp"
#include "bench_config.hpp"

namespace {

double Percentile(std::vector<double> v, int p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() * static_cast<std::size_t>(p) / 100];
}

void BM_PolicyStrikerStep(benchmark::State& state) {
  using Clock = std::chrono::steady_clock;
  const ace::app::AceConfig config = ace::bench::BenchmarkConfigWithSourceTreePaths();
  ace::sim::Simulator simulator(config.physics, config.joint_dynamics, config.joint_limits,
                                config.sim, config.world);
  ace::sim::World& world = simulator.world();
  const ace::sim::InitialStateSampler sampler(config.shots, world.predictor());
  ace::core::Rng rng = ace::core::Rng(config.sim.seed).Fork(ace::sim::kShotSamplingStream);
  std::vector<ace::sim::InitialState> shots;
  for (int i = 0; i < 64; ++i)
    shots.push_back(sampler.Sample(rng));

  ace::control::StepPlanner planner(world.limits(), ace::control::kPolicyHorizonSegments,
                                    world.period(), world.collision(),
                                    world.robot_config().collision_margin);
  const std::vector<double>& ready = world.robot_config().ready;
  planner.SetResetConfiguration(ready);
  ace::sim::HitPlanner hits(world);
  const int every = static_cast<int>(
      ace::sim::CommandPeriodsIn(config.policy.period, world.period(), "policy.period"));
  const std::size_t n = ready.size();
  std::vector<ace::control::JointSample> start(n);
  std::vector<double> action(2 * n);
  std::vector<double> observe_us, act_us, plan_us, step_us;
  ace::physics::Trajectory truth;
  ace::policy::ModelBasedStriker striker(hits, planner, ready, config.policy.striker);
  std::size_t shot = 0;
  bool new_shot = true;
  int k = 0;              // the shot's policy step
  int used = 0;           // samples of the accepted plan executed
  bool has_plan = false;  // this shot's
  std::int64_t planned = 0;
  for (auto _ : state) {
    if (new_shot || static_cast<std::size_t>(k * every) >= truth.samples.size()) {
      const ace::sim::InitialState& initial = shots[shot++ % shots.size()];
      world.predictor().Predict(initial.shot.State(), 0.0, 1.5, world.period(), truth);
      striker.Reset();
      for (std::size_t j = 0; j < n; ++j)
        start[j] = {ready[j], 0.0, 0.0};
      new_shot = false;
      has_plan = false;
      k = 0;
      used = 0;
    }
    const double t = k * every * world.period();
    const ace::physics::BallState& ball = truth.samples[static_cast<std::size_t>(k * every)].state;
    const auto t0 = Clock::now();
    planned += striker.Observe(t, ball, 0.0) == ace::sim::HitPlanStatus::kPlanned;
    const auto t1 = Clock::now();
    striker.Act(t, start, action);
    const auto t2 = Clock::now();
    if (planner.Plan(start, action) == ace::control::StepStatus::kOk) {
      used = 0;
      has_plan = true;
    }
    const auto t3 = Clock::now();
    const auto us = [](Clock::time_point a, Clock::time_point b) {
      return std::chrono::duration<double, std::micro>(b - a).count();
    };
    if (step_us.size() < (1u << 20)) {
      observe_us.push_back(us(t0, t1));
      act_us.push_back(us(t1, t2));
      plan_us.push_back(us(t2, t3));
      step_us.push_back(us(t0, t3));
    }
    used += every;
    ++k;
    // Without a plan of this shot's, or with the accepted one run out: the next shot.
    if (!has_plan || used > ace::control::kPolicyHorizonSegments) {
      new_shot = true;
      continue;
    }
    for (std::size_t j = 0; j < n; ++j)
      start[j] = planner.setpoint(used, static_cast<int>(j));
  }
  state.counters["p50_us"] = Percentile(step_us, 50);
  state.counters["p99_us"] = Percentile(step_us, 99);
  state.counters["observe_p50_us"] = Percentile(observe_us, 50);
  state.counters["observe_p99_us"] = Percentile(observe_us, 99);
  state.counters["act_p99_us"] = Percentile(act_us, 99);
  state.counters["plan_p50_us"] = Percentile(plan_us, 50);
  state.counters["plan_p99_us"] = Percentile(plan_us, 99);
  // Steps whose Observe() planned a hit (the others held a plan, or found none).
  state.counters["planned_fraction"] =
      static_cast<double>(planned) / static_cast<double>(std::max<std::size_t>(1, step_us.size()));
}
BENCHMARK(BM_PolicyStrikerStep)->Unit(benchmark::kMicrosecond);

}  // namespace
