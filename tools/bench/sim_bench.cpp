// Benchmark of whole simulated episodes: ball flight with its contacts, the robot's joint
// dynamics and kinematics at 1 kHz, the racket contact search, the collision check of every
// commanded pose and the sensor models, on one core. The figure is simulated seconds per wall
// second (issue 3 asks for >= 100x real time). Episodes are drawn from the shot datasets with a
// fixed seed and cycled, so every run plays the same episodes.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "ace/core/random.hpp"
#include "ace/sim/episode.hpp"
#include "ace/sim/event_camera.hpp"
#include "ace/spin/cmax.hpp"
#include "bench_config.hpp"

namespace {

void RunEpisodes(benchmark::State& state, bool scripted) {
  const ace::app::AceConfig config = ace::bench::BenchmarkConfigWithSourceTreePaths();
  ace::sim::Simulator simulator(config.physics, config.joint_dynamics, config.joint_limits,
                                config.sim, config.world);
  const ace::sim::InitialStateSampler sampler(config.shots, simulator.world().predictor());
  ace::core::Rng rng = ace::core::Rng(config.sim.seed).Fork(ace::sim::kShotSamplingStream);
  std::vector<ace::sim::InitialState> episodes;
  for (int i = 0; i < 64; ++i)
    episodes.push_back(sampler.Sample(rng));
  std::unique_ptr<ace::sim::RobotController> controller;
  if (scripted) {
    controller =
        std::make_unique<ace::sim::ScriptedStriker>(simulator.world(), config.world.scripted);
  } else {
    controller = std::make_unique<ace::sim::HoldController>(simulator.world());
  }
  double simulated = 0.0;
  std::size_t hits = 0;
  std::size_t k = 0;
  for (auto _ : state) {
    const ace::sim::EpisodeResult result = simulator.RunEpisode(episodes[k], *controller);
    simulated += result.t_end - result.t_start;
    hits += result.hit.has_value();
    k = (k + 1) % episodes.size();
  }
  state.counters["sim_s_per_s"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
  state.counters["hit_fraction"] =
      static_cast<double>(hits) / static_cast<double>(state.iterations());
  state.counters["sim_ms_per_episode"] = 1e3 * simulated / static_cast<double>(state.iterations());
}

void BM_SimEpisodeScripted(benchmark::State& state) {
  RunEpisodes(state, true);
}
BENCHMARK(BM_SimEpisodeScripted)->Unit(benchmark::kMillisecond);

void BM_SimEpisodeHold(benchmark::State& state) {
  RunEpisodes(state, false);
}
BENCHMARK(BM_SimEpisodeHold)->Unit(benchmark::kMillisecond);

// The ball of the event-camera benchmarks: at the default camera's target, its logo towards the
// camera (as `ace-tool events render` has it), 100 rps about an oblique axis.
ace::sim::BallMotion SpinningBall() {
  ace::sim::BallMotion motion;
  motion.p0 = Eigen::Vector3d(0.0, 0.0, 0.9);
  motion.orientation0 =
      Eigen::AngleAxisd(1.5707963267948966, Eigen::Vector3d::UnitX()).toRotationMatrix();
  motion.w = Eigen::Vector3d(0.3, 0.2, 1.0).normalized() * 100.0 * 2.0 * 3.141592653589793;
  return motion;
}

// One 15 ms spin window of a GCS event camera (sim/event_camera.hpp) at that ball, 3 m away
// through a 9000 px focal length (120 px across), default thresholds and noise.
void BM_SimEventCameraWindow(benchmark::State& state) {
  const ace::perception::CameraCalibration camera =
      ace::sim::StraightOnGcsCamera(Eigen::Vector3d(0.0, 0.0, 0.9), 3.0, 9000.0);
  const ace::sim::BallMotion motion = SpinningBall();
  std::size_t events = 0;
  std::uint64_t steps = 0;
  for (auto _ : state) {
    ace::sim::EventCameraRenderer renderer(camera, ace::sim::EventCameraParams{},
                                           ace::sim::BallAppearance{}, ace::sim::SceneLighting{},
                                           1);
    std::vector<ace::spin::Event> out;
    renderer.Render(motion, 0.0, 0.015, out);
    events = out.size();
    steps = renderer.steps();
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["events"] = static_cast<double>(events);
  state.counters["steps"] = static_cast<double>(steps);
}
BENCHMARK(BM_SimEventCameraWindow)->Unit(benchmark::kMillisecond);

// A window of the default GCS camera (as BM_SimEventCameraWindow's) on `motion` from 0 to
// `duration`, t_ref in its middle, the ball's centre and velocity exact.
ace::spin::CmaxWindow RenderedCmaxWindow(const ace::sim::BallMotion& motion, double duration,
                                         std::uint64_t seed) {
  const ace::perception::CameraCalibration calibration =
      ace::sim::StraightOnGcsCamera(Eigen::Vector3d(0.0, 0.0, 0.9), 3.0, 9000.0);
  ace::sim::EventCameraRenderer renderer(calibration, ace::sim::EventCameraParams{},
                                         ace::sim::BallAppearance{}, ace::sim::SceneLighting{},
                                         seed);
  std::vector<ace::spin::Event> events;
  renderer.Render(motion, 0.0, duration, events);
  const ace::perception::CameraModel camera(calibration);
  ace::spin::CmaxWindow window;
  window.camera_centre = camera.centre();
  window.t_ref = duration / 2;
  window.ball_centre = motion.Position(window.t_ref);
  window.ball_velocity = motion.v;
  for (const ace::spin::Event& e : events) {
    window.rays.push_back(camera.Ray(Eigen::Vector2d(e.x, e.y)));
    window.times.push_back((static_cast<double>(e.t_us) + 0.5) * 1e-6);
  }
  return window;
}

// The start CMax gets from the fast estimator: `percent` off in magnitude (faster or slower) and
// `degrees` off in axis.
Eigen::Vector3d PerturbedStart(const Eigen::Vector3d& w, double percent, double degrees,
                               bool faster) {
  return Eigen::AngleAxisd(degrees * 3.141592653589793 / 180.0, w.normalized().unitOrthogonal()) *
         w * (1.0 + (faster ? 0.01 : -0.01) * percent);
}

// The window CMax needs: 2 rad of rotation at the starting spin, at least 10 ms.
double CmaxWindowLength(const Eigen::Vector3d& start) {
  return std::clamp(2.0 / start.norm(), 0.010, 0.040);
}

// CMax on one view's 10 ms window of that camera (100 rps, the logo towards the camera), from
// the fast estimator's typical error (10 % fast, 8 degrees off): the accurate estimator's time
// per window and view against issue 5's 5 ms on one core.
void BM_SpinCmaxWindow(benchmark::State& state) {
  const ace::sim::BallMotion motion = SpinningBall();
  const ace::spin::CmaxWindow window = RenderedCmaxWindow(motion, 0.010, 1);
  const Eigen::Vector3d start = PerturbedStart(motion.w, 10.0, 8.0, true);
  const ace::spin::CmaxEstimator cmax;
  ace::spin::CmaxResult result;
  for (auto _ : state) {
    result = cmax.Estimate(window, start);
    benchmark::DoNotOptimize(result.w.data());
  }
  state.counters["events"] = static_cast<double>(result.events_used);
  state.counters["iterations"] = result.iterations;
  state.counters["evaluations"] = result.evaluations;
  state.counters["error_percent"] = 100.0 * (result.w - motion.w).norm() / motion.w.norm();
}
BENCHMARK(BM_SpinCmaxWindow)->Unit(benchmark::kMillisecond);

// CMax across spin rates: a window at the argument's rate (rps) about an oblique axis, as long as
// the caller makes it, the logo at a fixed oblique orientation, from 10 % slow and 8 degrees off.
void BM_SpinCmaxRate(benchmark::State& state) {
  ace::sim::BallMotion motion;
  motion.p0 = Eigen::Vector3d(0.0, 0.0, 0.9);
  motion.orientation0 =
      Eigen::AngleAxisd(2.0, Eigen::Vector3d(0.6, -0.3, 0.7).normalized()).toRotationMatrix();
  motion.w = Eigen::Vector3d(-0.5, 0.4, 0.8).normalized() * static_cast<double>(state.range(0)) *
             2.0 * 3.141592653589793;
  const Eigen::Vector3d start = PerturbedStart(motion.w, 10.0, 8.0, false);
  const double duration = CmaxWindowLength(start);
  const ace::spin::CmaxWindow window = RenderedCmaxWindow(motion, duration, 2);
  const ace::spin::CmaxEstimator cmax;
  ace::spin::CmaxResult result;
  for (auto _ : state) {
    result = cmax.Estimate(window, start);
    benchmark::DoNotOptimize(result.w.data());
  }
  state.counters["window_ms"] = 1e3 * duration;
  state.counters["window_events"] = static_cast<double>(window.rays.size());
  state.counters["evaluations"] = result.evaluations;
  state.counters["error_percent"] = 100.0 * (result.w - motion.w).norm() / motion.w.norm();
}
BENCHMARK(BM_SpinCmaxRate)->Arg(10)->Arg(50)->Arg(100)->Arg(150)->Unit(benchmark::kMillisecond);

// CMax over 24 windows of random spins (10-150 rps, random axes and orientations, seeded), each as
// long as the caller makes it, from a start the arguments' percent and degrees off (alternately
// fast and slow): one iteration estimates all 24. The counters give the distribution over the
// windows of their time (each window's median over the iterations), evaluations and errors.
void BM_SpinCmaxSweep(benchmark::State& state) {
  const double percent = static_cast<double>(state.range(0));
  const double degrees = static_cast<double>(state.range(1));
  struct Case {
    Eigen::Vector3d w, start;
    ace::spin::CmaxWindow window;
  };
  std::vector<Case> cases;
  ace::core::Rng rng(77);
  for (int i = 0; i < 24; ++i) {
    ace::sim::BallMotion motion;
    motion.p0 = Eigen::Vector3d(0.0, 0.0, 0.9);
    const Eigen::Vector3d axis(rng.Normal(), rng.Normal(), rng.Normal());
    motion.w = axis.normalized() * rng.Uniform(10.0, 150.0) * 2.0 * 3.141592653589793;
    const Eigen::Vector3d tilt(rng.Normal(), rng.Normal(), rng.Normal());
    motion.orientation0 = Eigen::AngleAxisd(rng.Uniform(0.0, 6.283185307179586), tilt.normalized())
                              .toRotationMatrix();
    Case c;
    c.w = motion.w;
    c.start = PerturbedStart(motion.w, percent, degrees, i % 2 == 1);
    c.window =
        RenderedCmaxWindow(motion, CmaxWindowLength(c.start), static_cast<std::uint64_t>(1000 + i));
    cases.push_back(std::move(c));
  }
  const ace::spin::CmaxEstimator cmax;
  std::vector<std::vector<double>> times(cases.size());
  std::vector<double> magnitude(cases.size()), axis(cases.size()), chi2(cases.size()),
      evaluations(cases.size());
  for (auto _ : state) {
    for (std::size_t i = 0; i < cases.size(); ++i) {
      const auto start = std::chrono::steady_clock::now();
      const ace::spin::CmaxResult r = cmax.Estimate(cases[i].window, cases[i].start);
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
              .count();
      times[i].push_back(ms);
      evaluations[i] = r.evaluations;
      magnitude[i] = 100.0 * std::abs(r.w.norm() - cases[i].w.norm()) / cases[i].w.norm();
      const Eigen::Vector3d e = r.w - cases[i].w;
      chi2[i] = r.status == ace::spin::CmaxStatus::kOk ? e.dot(r.covariance.inverse() * e) : 1e9;
      axis[i] = std::acos(std::clamp(r.w.normalized().dot(cases[i].w.normalized()), -1.0, 1.0)) *
                180.0 / 3.141592653589793;
    }
  }
  const auto quantile = [](std::vector<double> v, double q) {
    std::sort(v.begin(), v.end());
    return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
  };
  std::vector<double> milliseconds;  // each window's median over the iterations
  for (const std::vector<double>& t : times)
    milliseconds.push_back(quantile(t, 0.5));
  state.counters["window_ms_median"] = quantile(milliseconds, 0.5);
  state.counters["window_ms_p90"] = quantile(milliseconds, 0.9);
  state.counters["window_ms_max"] = quantile(milliseconds, 1.0);
  state.counters["evaluations_median"] = quantile(evaluations, 0.5);
  state.counters["magnitude_percent_median"] = quantile(magnitude, 0.5);
  state.counters["magnitude_percent_max"] = quantile(magnitude, 1.0);
  state.counters["axis_deg_median"] = quantile(axis, 0.5);
  state.counters["axis_deg_max"] = quantile(axis, 1.0);
  // e' S^-1 e: chi-square(3)'s median is 2.37 when the covariance is right.
  state.counters["chi2_median"] = quantile(chi2, 0.5);
}
// The fast estimator's typical error (the paper's online CNN: 8.8 % and 6.4 degrees), and twice.
BENCHMARK(BM_SpinCmaxSweep)->Args({10, 8})->Args({20, 15})->Unit(benchmark::kMillisecond);

}  // namespace
