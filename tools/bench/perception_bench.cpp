// Benchmarks of the ball-triangulation pipeline on one core: one 9-camera frame from the masks'
// datagrams to the 3D point (decode, connected components, shape check and choice,
// triangulation), against issue 4's 100 us budget; and the triangulation's Gauss-Newton against
// Ceres on the same views with the same analytic Jacobians, which is why the triangulator is
// our own (docs/perception.md). Frames are rendered by the simulator's camera masks at the
// default noise on the default rig, from a fixed seed.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <ceres/ceres.h>

#include "ace/core/random.hpp"
#include "ace/perception/ball_candidates.hpp"
#include "ace/perception/camera_model.hpp"
#include "ace/perception/mask_blobs.hpp"
#include "ace/perception/mask_packet.hpp"
#include "ace/perception/triangulator.hpp"
#include "ace/sim/camera_masks.hpp"

namespace {

using namespace ace::perception;

constexpr double kBallRadius = 0.02;

std::vector<CameraModel> DefaultRig() {
  const std::filesystem::path dir = std::filesystem::path(ACE_SOURCE_DIR) / "calibration";
  std::vector<CameraModel> rig;
  for (int k = 0; k < 9; ++k)
    rig.emplace_back(ReadCalibration(dir / ("cam" + std::to_string(k) + ".yaml")));
  return rig;
}

struct Frame {
  Eigen::Vector3d truth;
  Eigen::Vector3d predicted;  // what the tracker would predict: 5 mm off
  std::vector<std::vector<std::vector<std::uint8_t>>> datagrams;  // per camera
};

// 64 frames of a ball flying through the volume at up to 15 m/s.
std::vector<Frame> RenderFrames(const std::vector<CameraModel>& rig) {
  ace::sim::CameraMaskRenderer renderer(rig, ace::sim::CameraMaskParams{}, 1);
  ace::core::Rng rng(2);
  std::vector<Frame> frames;
  std::vector<MaskRun> runs;
  for (int i = 0; i < 64; ++i) {
    Frame f;
    f.truth = {rng.Uniform(-2.8, 2.8), rng.Uniform(-0.7, 0.7), rng.Uniform(0.04, 0.94)};
    f.predicted = f.truth + Eigen::Vector3d(0.003, -0.003, 0.002);
    const Eigen::Vector3d v(rng.Uniform(-15.0, 15.0), rng.Uniform(-3.0, 3.0),
                            rng.Uniform(-4.0, 4.0));
    for (std::size_t k = 0; k < rig.size(); ++k) {
      renderer.Render(k, f.truth, v, kBallRadius, {}, runs);
      MaskHeader header;
      header.camera_id = static_cast<std::uint16_t>(rig[k].calibration().id);
      header.trigger_index = static_cast<std::uint64_t>(i);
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

void BM_PerceptionFrame(benchmark::State& state) {
  const std::vector<CameraModel> rig = DefaultRig();
  const std::vector<Frame> frames = RenderFrames(rig);
  MaskBlobExtractor extractor(4096);
  std::vector<MaskRun> runs(4096);
  std::vector<TriangulationView> views(rig.size());
  std::vector<double> micros;
  micros.reserve(200000);
  std::size_t frame_index = 0;
  int failures = 0;
  double views_used = 0.0;
  for (auto _ : state) {
    const Frame& frame = frames[frame_index++ % frames.size()];
    const auto begin = std::chrono::steady_clock::now();
    std::size_t view_count = 0;
    for (std::size_t k = 0; k < rig.size(); ++k) {
      std::size_t run_count = 0;
      for (const auto& datagram : frame.datagrams[k]) {
        MaskFragment fragment;
        if (DecodeMaskFragment(datagram, fragment) != MaskPacketError::kNone) continue;
        for (std::uint32_t i = 0; i < fragment.run_count && run_count < runs.size(); ++i)
          runs[run_count++] = fragment.Run(i);
      }
      const auto blobs = extractor.Extract(std::span(runs.data(), run_count));
      const auto outline = ProjectBallOutline(rig[k], frame.predicted, kBallRadius);
      if (!outline) continue;
      const auto chosen =
          SelectBallCandidate(blobs, ExpectationFromOutline(*outline, 30.0), BallShapeLimits{});
      if (!chosen) continue;
      views[view_count++] = {&rig[k], {blobs[*chosen].u, blobs[*chosen].v}, 0.3};
    }
    TriangulatedPoint point;
    const TriangulationStatus status =
        Triangulate(std::span(views.data(), view_count), TriangulatorSettings{}, point);
    benchmark::DoNotOptimize(point);
    const auto end = std::chrono::steady_clock::now();
    if (micros.size() < micros.capacity()) {
      micros.push_back(std::chrono::duration<double, std::micro>(end - begin).count());
    }
    failures += status != TriangulationStatus::kOk;
    views_used += static_cast<double>(view_count);
  }
  Percentiles(state, micros);
  const auto n = static_cast<double>(state.iterations());
  state.counters["views"] = views_used / n;
  state.counters["failures"] = failures;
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
