// Bundle adjustment of the camera rig with Ceres: angle-axis poses, optional intrinsics, ball
// positions, Huber loss, Schur elimination of the points.
#include "ace/perception/rig_calibration.hpp"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "ace/perception/triangulator.hpp"

namespace ace::perception {
namespace {

// Per camera: angle-axis (3), translation (3); intrinsics: f, cx, cy, k1, k2, p1, p2, k3.
constexpr int kPose = 6;
constexpr int kIntrinsics = 8;

// The camera model's projection (camera_model.hpp) written over T for automatic derivatives;
// tested equal to CameraModel::Project.
template <typename T>
void Project(const T* pose, const T* intrinsics, const T* point, T* pixel) {
  T c[3];
  ceres::AngleAxisRotatePoint(pose, point, c);
  c[0] += pose[3];
  c[1] += pose[4];
  c[2] += pose[5];
  const T a = c[0] / c[2];
  const T b = c[1] / c[2];
  const T& f = intrinsics[0];
  const T& k1 = intrinsics[3];
  const T& k2 = intrinsics[4];
  const T& p1 = intrinsics[5];
  const T& p2 = intrinsics[6];
  const T& k3 = intrinsics[7];
  const T r2 = a * a + b * b;
  const T s = T(1.0) + r2 * (k1 + r2 * (k2 + r2 * k3));
  const T ad = a * s + T(2.0) * p1 * a * b + p2 * (r2 + T(2.0) * a * a);
  const T bd = b * s + p1 * (r2 + T(2.0) * b * b) + T(2.0) * p2 * a * b;
  pixel[0] = f * ad + intrinsics[1];
  pixel[1] = f * bd + intrinsics[2];
}

struct Reprojection {
  double u, v;
  template <typename T>
  bool operator()(const T* pose, const T* intrinsics, const T* point, T* residual) const {
    T pixel[2];
    Project(pose, intrinsics, point, pixel);
    residual[0] = pixel[0] - T(u);
    residual[1] = pixel[1] - T(v);
    return true;
  }
};

struct CameraBlocks {
  double pose[kPose];
  double intrinsics[kIntrinsics];
};

CameraBlocks ToBlocks(const CameraCalibration& c) {
  CameraBlocks b;
  const Eigen::Matrix<double, 3, 3, Eigen::ColMajor> r = c.rotation;
  ceres::RotationMatrixToAngleAxis(r.data(), b.pose);
  for (int i = 0; i < 3; ++i)
    b.pose[3 + i] = c.translation[i];
  // One focal length: fx and fy of the placed rig are equal (square pixels).
  b.intrinsics[0] = std::sqrt(c.camera_matrix(0, 0) * c.camera_matrix(1, 1));
  b.intrinsics[1] = c.camera_matrix(0, 2);
  b.intrinsics[2] = c.camera_matrix(1, 2);
  const auto& [k1, k2, p1, p2, k3] = c.distortion;
  b.intrinsics[3] = k1;
  b.intrinsics[4] = k2;
  b.intrinsics[5] = p1;
  b.intrinsics[6] = p2;
  b.intrinsics[7] = k3;
  return b;
}

CameraCalibration FromBlocks(CameraCalibration c, const CameraBlocks& b) {
  Eigen::Matrix<double, 3, 3, Eigen::ColMajor> r;
  ceres::AngleAxisToRotationMatrix(b.pose, r.data());
  c.rotation = r;
  c.translation = {b.pose[3], b.pose[4], b.pose[5]};
  c.camera_matrix << b.intrinsics[0], 0.0, b.intrinsics[1], 0.0, b.intrinsics[0], b.intrinsics[2],
      0.0, 0.0, 1.0;
  c.distortion = {b.intrinsics[3], b.intrinsics[4], b.intrinsics[5], b.intrinsics[6],
                  b.intrinsics[7]};
  return c;
}

[[noreturn]] void Fail(const std::filesystem::path& path, std::size_t line,
                       const std::string& what) {
  throw std::runtime_error(path.string() + ":" + std::to_string(line) + ": " + what);
}

}  // namespace

std::vector<BallObservation> ReadBallObservations(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": cannot be read");
  std::string line;
  std::size_t number = 0;
  if (!std::getline(in, line)) Fail(path, 1, "empty (expected the header frame,camera_id,u,v)");
  ++number;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line != "frame,camera_id,u,v") Fail(path, 1, "expected the header frame,camera_id,u,v");
  std::vector<BallObservation> out;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    std::istringstream fields(line);
    BallObservation o;
    char c1 = 0, c2 = 0, c3 = 0;
    long long frame = -1;
    if (!(fields >> frame >> c1 >> o.camera_id >> c2 >> o.u >> c3 >> o.v) || c1 != ',' ||
        c2 != ',' || c3 != ',' || frame < 0 || !std::isfinite(o.u) || !std::isfinite(o.v)) {
      Fail(path, number, "expected frame (>= 0),camera_id,u,v with finite u and v");
    }
    std::string rest;
    if (fields >> rest) Fail(path, number, "expected four fields, found more");
    o.frame = static_cast<std::uint64_t>(frame);
    out.push_back(o);
  }
  return out;
}

void WriteBallObservations(const std::filesystem::path& path,
                           const std::vector<BallObservation>& observations) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path.string() + ": cannot be written");
  out.precision(17);
  out << "frame,camera_id,u,v\n";
  for (const BallObservation& o : observations)
    out << o.frame << ',' << o.camera_id << ',' << o.u << ',' << o.v << '\n';
  if (!out) throw std::runtime_error(path.string() + ": cannot be written");
}

RigCalibrationResult CalibrateRig(const std::vector<CameraCalibration>& start,
                                  const std::vector<BallObservation>& observations,
                                  const RigCalibrationSettings& settings) {
  std::map<int, std::size_t> index;  // camera id -> rig index
  for (std::size_t k = 0; k < start.size(); ++k)
    index[start[k].id] = k;
  if (settings.fixed_cameras.size() < 2) {
    throw std::invalid_argument(
        "calibration: expected at least two fixed cameras (a ball carries no scale)");
  }
  for (const int id : settings.fixed_cameras) {
    if (!index.count(id)) {
      throw std::invalid_argument("calibration: fixed camera " + std::to_string(id) +
                                  " is not in the rig");
    }
  }
  std::vector<CameraModel> models;
  for (const CameraCalibration& c : start)
    models.emplace_back(c);

  // Frames: their observations, triangulated with the starting rig (consensus drops wrong
  // detections; they are left out of the adjustment).
  std::map<std::uint64_t, std::vector<const BallObservation*>> frames;
  for (const BallObservation& o : observations) {
    if (index.count(o.camera_id)) frames[o.frame].push_back(&o);
  }
  struct Frame {
    Eigen::Vector3d point;
    std::vector<const BallObservation*> seen;
  };
  std::vector<Frame> adjusted;
  RigCalibrationResult result;
  TriangulatorSettings triangulation;
  triangulation.inlier_threshold = 20.0;  // the starting rig may be pixels off
  for (const auto& [frame, seen] : frames) {
    std::vector<TriangulationView> views;
    for (const BallObservation* o : seen)
      views.push_back({&models[index[o->camera_id]], {o->u, o->v}, 1.0});
    TriangulatedPoint point;
    if (Triangulate(views, triangulation, point) != TriangulationStatus::kOk) {
      ++result.frames_dropped;
      continue;
    }
    Frame f;
    f.point = point.p;
    for (std::size_t i = 0; i < seen.size(); ++i) {
      if ((point.inliers >> i) & 1u) f.seen.push_back(seen[i]);
    }
    adjusted.push_back(std::move(f));
  }
  if (adjusted.size() < 10) {
    throw std::runtime_error("calibration: only " + std::to_string(adjusted.size()) +
                             " frames could be triangulated with the starting rig (expected at "
                             "least 10)");
  }
  result.frames = adjusted.size();

  std::vector<CameraBlocks> blocks;
  for (const CameraCalibration& c : start)
    blocks.push_back(ToBlocks(c));
  const auto rms = [&](std::vector<double>& squares, std::vector<std::size_t>& counts) {
    squares.assign(start.size(), 0.0);
    counts.assign(start.size(), 0);
    for (const Frame& f : adjusted) {
      for (const BallObservation* o : f.seen) {
        const std::size_t k = index[o->camera_id];
        double pixel[2];
        Project(blocks[k].pose, blocks[k].intrinsics, f.point.data(), pixel);
        squares[k] += (pixel[0] - o->u) * (pixel[0] - o->u) + (pixel[1] - o->v) * (pixel[1] - o->v);
        ++counts[k];
      }
    }
  };
  std::vector<double> before;
  std::vector<std::size_t> counts;
  rms(before, counts);

  ceres::Problem problem;
  for (Frame& f : adjusted) {
    for (const BallObservation* o : f.seen) {
      CameraBlocks& b = blocks[index[o->camera_id]];
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<Reprojection, 2, kPose, kIntrinsics, 3>(
              new Reprojection{o->u, o->v}),
          new ceres::HuberLoss(settings.huber), b.pose, b.intrinsics, f.point.data());
    }
  }
  for (std::size_t k = 0; k < start.size(); ++k) {
    if (!problem.HasParameterBlock(blocks[k].pose)) continue;
    if (settings.fixed_cameras.count(start[k].id)) {
      problem.SetParameterBlockConstant(blocks[k].pose);
      problem.SetParameterBlockConstant(blocks[k].intrinsics);
    } else if (!settings.intrinsics) {
      problem.SetParameterBlockConstant(blocks[k].intrinsics);
    } else {
      // f, cx, cy, k1, k2 free; the tangential terms and k3 stay (weakly observable from a
      // ball's centres alone).
      problem.SetManifold(blocks[k].intrinsics, new ceres::SubsetManifold(kIntrinsics, {5, 6, 7}));
    }
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::SPARSE_SCHUR;
  options.max_num_iterations = settings.max_iterations;
  options.function_tolerance = 1e-12;
  options.parameter_tolerance = 1e-12;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  result.iterations = static_cast<int>(summary.iterations.size());
  result.report = summary.BriefReport();

  std::vector<double> after;
  rms(after, counts);
  for (std::size_t k = 0; k < start.size(); ++k) {
    result.cameras.push_back(FromBlocks(start[k], blocks[k]));
    CameraResidual r;
    r.camera_id = start[k].id;
    r.observations = counts[k];
    if (counts[k] > 0) {
      r.rms_before = std::sqrt(before[k] / static_cast<double>(counts[k]));
      r.rms_after = std::sqrt(after[k] / static_cast<double>(counts[k]));
    }
    result.residuals.push_back(r);
  }
  return result;
}

}  // namespace ace::perception
