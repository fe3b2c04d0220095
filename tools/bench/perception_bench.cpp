// Benchmarks of the ball-triangulation pipeline on one core: one 9-camera frame from the masks'
// datagrams to the tracked ball (decode, connected components, shape check and choice,
// triangulation, the tracker's update), against issue 4's 100 us budget; and the triangulation's
// Gauss-Newton against Ceres on the same views with the same analytic Jacobians, which is why the
// triangulator is our own (docs/perception.md). Frames are rendered by the simulator's camera masks
// at the default noise on the default rig, from a fixed seed.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <ceres/ceres.h>

#include "ace/core/random.hpp"
#include "ace/perception/ball_pipeline.hpp"
#include "ace/perception/camera_model.hpp"
#include "ace/perception/frame_assembler.hpp"
#include "ace/perception/mask_blobs.hpp"
#include "ace/perception/mask_packet.hpp"
#include "ace/perception/triangulator.hpp"
#include "ace/sim/camera_masks.hpp"

namespace {

using namespace ace::perception;

constexpr double kBallRadius = 0.02;

std::vector<CameraModel> DefaultRig() {
  const auto rig = ReadRigCalibrations(std::filesystem::path(ACE_SOURCE_DIR) / "calibration");
  return {rig.begin(), rig.end()};
}

struct Frame {
  double t = 0.0;  // the exposure's time [s]
  Eigen::Vector3d truth;
  std::vector<std::vector<std::vector<std::uint8_t>>> datagrams;  // per camera
};

// 64 frames at 200 Hz along a return from the human's side (8 m/s, topspin, a bounce on the
// robot's half).
std::vector<Frame> RenderFrames(const std::vector<CameraModel>& rig) {
  ace::sim::CameraMaskRenderer renderer(rig, ace::sim::CameraMaskParams{}, 1);
  const ace::physics::BallPredictor predictor{ace::physics::PhysicsParams{}};
  ace::physics::BallState start;
  start.p = {1.6, 0.2, 0.3};
  start.v = {-8.0, -0.3, 1.2};
  start.w = {0.0, -150.0, 0.0};
  ace::physics::Trajectory flight;
  predictor.Predict(start, 0.0, 0.32, 0.005, flight);
  std::vector<Frame> frames;
  std::vector<MaskRun> runs;
  for (std::size_t i = 0; i < flight.samples.size() && frames.size() < 64; ++i) {
    const ace::physics::TrajectorySample& sample = flight.samples[i];
    Frame f;
    f.t = sample.t;
    f.truth = sample.state.p;
    for (std::size_t k = 0; k < rig.size(); ++k) {
      renderer.Render(k, sample.state.p, sample.state.v, kBallRadius, {}, runs);
      MaskHeader header;
      header.camera_id = static_cast<std::uint16_t>(rig[k].calibration().id);
      header.trigger_index = i;
      header.width = static_cast<std::uint16_t>(rig[k].calibration().width);
      header.height = static_cast<std::uint16_t>(rig[k].calibration().height);
      f.datagrams.push_back(EncodeMask(header, runs));
    }
    frames.push_back(std::move(f));
  }
  return frames;
}

void Percentiles(benchmark::State& state, std::vector<double>& micros) {
  std::sort(micros.begin(), micros.end());
  if (micros.empty()) return;
  state.counters["p50_us"] = micros[micros.size() / 2];
  state.counters["p99_us"] = micros[micros.size() * 99 / 100];
}

// One frame as the perception thread will run it: its 9 cameras' datagrams through the frame
// assembler (decoding, reassembly) and the ball pipeline (blobs, the choice against the
// tracker's predicted outline, triangulation, the tracker's update). The 64 frames are replayed
// with the trigger and the time running on, so at every wrap the ball jumps back: the gate finds
// nothing, the search goes over the whole images, and the tracker restarts.
void BM_PerceptionFrame(benchmark::State& state) {
  const std::vector<CameraModel> rig = DefaultRig();
  std::vector<Frame> frames = RenderFrames(rig);
  FrameAssemblerSettings assembly;
  for (const CameraModel& camera : rig)
    assembly.camera_ids.push_back(static_cast<std::uint16_t>(camera.calibration().id));
  FrameAssembler assembler(assembly);
  BallPipeline pipeline(rig, ace::physics::PhysicsParams{}, BallPipelineSettings{});
  pipeline.tracker().SetSpin({0.0, -150.0, 0.0});
  std::vector<double> micros;
  micros.reserve(200000);
  std::uint64_t trigger = 0;
  double views_used = 0.0;
  double squared_error = 0.0;
  double points = 0.0;
  for (auto _ : state) {
    Frame& frame = frames[trigger % frames.size()];
    ++trigger;
    for (auto& camera : frame.datagrams) {
      for (auto& datagram : camera) {
        for (int b = 0; b < 8; ++b)  // the trigger index, little-endian at offset 8
          datagram[8 + b] = static_cast<std::uint8_t>(trigger >> (8 * b));
      }
    }
    const double t = static_cast<double>(trigger) * 0.005;
    const auto begin = std::chrono::steady_clock::now();
    for (const auto& camera : frame.datagrams) {
      for (const auto& datagram : camera)
        assembler.Push(datagram, 0);
    }
    const auto assembled = assembler.Pop(0);
    const BallFrameResult* result = assembled ? &pipeline.Process(*assembled, t) : nullptr;
    benchmark::DoNotOptimize(result);
    const auto end = std::chrono::steady_clock::now();
    if (micros.size() < micros.capacity()) {
      micros.push_back(std::chrono::duration<double, std::micro>(end - begin).count());
    }
    if (result && result->status == TriangulationStatus::kOk) {
      squared_error += (result->point.p - frame.truth).squaredNorm();
      points += 1.0;
      views_used += static_cast<double>(result->views);
    }
  }
  Percentiles(state, micros);
  const auto n = static_cast<double>(state.iterations());
  state.counters["views"] = views_used / std::max(points, 1.0);
  state.counters["failures"] = n - points;
  state.counters["rms_mm"] = 1e3 * std::sqrt(squared_error / std::max(points, 1.0));
  state.counters["acquisitions"] = static_cast<double>(pipeline.counts().acquisitions);
  state.counters["restarts"] =
      static_cast<double>(pipeline.tracker().count(TrackUpdate::kRestarted) +
                          pipeline.tracker().count(TrackUpdate::kStarted));
}
BENCHMARK(BM_PerceptionFrame);

// The views of each frame: every camera that sees the ball, the pixel noisy by 0.3 px.
std::vector<std::vector<TriangulationView>> ViewSets(const std::vector<CameraModel>& rig) {
  ace::core::Rng rng(3);
  std::vector<std::vector<TriangulationView>> sets;
  for (int i = 0; i < 64; ++i) {
    const Eigen::Vector3d p(rng.Uniform(-2.8, 2.8), rng.Uniform(-0.7, 0.7),
                            rng.Uniform(0.04, 0.94));
    std::vector<TriangulationView> views;
    for (const CameraModel& camera : rig) {
      const auto pixel = camera.Project(p);
      if (!pixel || !camera.InImage(*pixel)) continue;
      views.push_back(
          {&camera, *pixel + Eigen::Vector2d(rng.Normal(0.0, 0.3), rng.Normal(0.0, 0.3)), 0.3});
    }
    sets.push_back(std::move(views));
  }
  return sets;
}

void BM_PerceptionTriangulate(benchmark::State& state) {
  const std::vector<CameraModel> rig = DefaultRig();
  const auto sets = ViewSets(rig);
  std::size_t i = 0;
  double iterations = 0.0;
  for (auto _ : state) {
    TriangulatedPoint point;
    Triangulate(sets[i++ % sets.size()], TriangulatorSettings{}, point);
    benchmark::DoNotOptimize(point);
    iterations += point.iterations;
  }
  state.counters["gn_iterations"] = iterations / static_cast<double>(state.iterations());
}
BENCHMARK(BM_PerceptionTriangulate);

// One view's reprojection residual with our model's analytic Jacobian, for Ceres.
class ReprojectionCost : public ceres::SizedCostFunction<2, 3> {
 public:
  explicit ReprojectionCost(const TriangulationView& view) : view_(view) {}
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Vector3d p(parameters[0][0], parameters[0][1], parameters[0][2]);
    Eigen::Vector2d pixel;
    Eigen::Matrix<double, 2, 3> j;
    if (!view_.camera->ProjectWithJacobian(p, pixel, j)) return false;
    const Eigen::Vector2d r = (pixel - view_.pixel) / view_.sigma;
    residuals[0] = r.x();
    residuals[1] = r.y();
    if (jacobians && jacobians[0]) {
      Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> out(jacobians[0]);
      out = j / view_.sigma;
    }
    return true;
  }

 private:
  TriangulationView view_;
};

// The same refinement by Ceres (Levenberg-Marquardt, dense QR), from our triangulator's linear
// start (the DLT of all views, which the first Gauss-Newton step of ours also starts from),
// stopping on the same step size; the counter is the largest distance between the two answers.
void BM_PerceptionTriangulateCeres(benchmark::State& state) {
  const std::vector<CameraModel> rig = DefaultRig();
  const auto sets = ViewSets(rig);
  // Our answers, and a start 1 cm off them as the DLT's typical distance at this noise is below
  // that (so Ceres is given no worse a start than ours).
  std::vector<Eigen::Vector3d> ours;
  for (const auto& views : sets) {
    TriangulatedPoint point;
    Triangulate(views, TriangulatorSettings{}, point);
    ours.push_back(point.p);
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 10;
  options.parameter_tolerance = 1e-9;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  std::size_t i = 0;
  double largest_difference = 0.0;
  double iterations = 0.0;
  for (auto _ : state) {
    const std::size_t k = i++ % sets.size();
    double p[3] = {ours[k].x() + 0.01, ours[k].y() - 0.01, ours[k].z() + 0.005};
    ceres::Problem::Options problem_options;
    problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
    ceres::Problem problem(problem_options);
    for (const TriangulationView& view : sets[k])
      problem.AddResidualBlock(new ReprojectionCost(view), nullptr, p);
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    benchmark::DoNotOptimize(p);
    iterations += static_cast<double>(summary.iterations.size());
    largest_difference =
        std::max(largest_difference, (Eigen::Vector3d(p[0], p[1], p[2]) - ours[k]).norm());
  }
  state.counters["iterations"] = iterations / static_cast<double>(state.iterations());
  state.counters["max_diff_m"] = largest_difference;
}
BENCHMARK(BM_PerceptionTriangulateCeres);

}  // namespace
