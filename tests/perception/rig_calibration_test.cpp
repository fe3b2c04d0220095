// Bundle adjustment of the rig on synthetic observations of a ball moved through the volume:
// a perturbed rig is brought back to the true one, intrinsics too, wrong detections do not
// matter; the observation files and the refusals.
#include "ace/perception/rig_calibration.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "ace/core/random.hpp"
#include "default_rig.hpp"

namespace ace::perception {
namespace {

using ::testing::HasSubstr;

std::filesystem::path TempPath(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("ace_rig_calibration_" + std::to_string(::getpid()) + "_" + name);
}

std::vector<CameraCalibration> TrueRig() {
  std::vector<CameraCalibration> rig;
  for (const CameraModel& camera : test::DefaultRig())
    rig.push_back(test::WithDistortion(camera).calibration());
  return rig;
}

// `frames` ball positions over the volume, seen by every camera that has it on its image, the
// pixels noisy by `noise`.
std::vector<BallObservation> Observe(const std::vector<CameraCalibration>& rig, int frames,
                                     double noise, core::Rng& rng) {
  std::vector<CameraModel> models(rig.begin(), rig.end());
  std::vector<BallObservation> out;
  for (int f = 0; f < frames; ++f) {
    const Eigen::Vector3d p(rng.Uniform(-2.8, 2.8), rng.Uniform(-0.75, 0.75),
                            rng.Uniform(0.02, 1.0));
    for (const CameraModel& camera : models) {
      const auto pixel = camera.Project(p);
      if (!pixel || !camera.InImage(*pixel)) continue;
      out.push_back({static_cast<std::uint64_t>(f), camera.calibration().id,
                     pixel->x() + rng.Normal(0.0, noise), pixel->y() + rng.Normal(0.0, noise)});
    }
  }
  return out;
}

// The rig with every camera but the fixed ones moved by up to `shift` and turned by up to
// `turn` about a random axis.
std::vector<CameraCalibration> Perturbed(std::vector<CameraCalibration> rig, double shift,
                                         double turn, core::Rng& rng) {
  for (CameraCalibration& c : rig) {
    if (c.id == 0 || c.id == 1) continue;
    const Eigen::Vector3d axis =
        Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()).normalized();
    const Eigen::Matrix3d turned = Eigen::AngleAxisd(turn, axis).toRotationMatrix() * c.rotation;
    const Eigen::Vector3d centre =
        -c.rotation.transpose() * c.translation +
        shift * Eigen::Vector3d(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    c.rotation = turned;
    c.translation = -turned * centre;
  }
  return rig;
}

double CentreDistance(const CameraCalibration& a, const CameraCalibration& b) {
  return (CameraModel(a).centre() - CameraModel(b).centre()).norm();
}

double RotationAngle(const CameraCalibration& a, const CameraCalibration& b) {
  return Eigen::AngleAxisd(a.rotation * b.rotation.transpose()).angle();
}

TEST(RigCalibration, ExactObservationsOfTheTrueRigHaveNoResidual) {
  // The adjustment's own projection (over Ceres' jets) is the camera model's: zero residual on
  // the true rig with distortion, before and after.
  const std::vector<CameraCalibration> rig = TrueRig();
  core::Rng rng(1);
  const auto observations = Observe(rig, 50, 0.0, rng);
  RigCalibrationSettings settings;
  settings.fixed_cameras = {0, 1};
  const RigCalibrationResult r = CalibrateRig(rig, observations, settings);
  EXPECT_EQ(r.frames, 50u);
  for (const CameraResidual& c : r.residuals) {
    EXPECT_LT(c.rms_before, 1e-6) << c.camera_id;
    EXPECT_LT(c.rms_after, 1e-6) << c.camera_id;
  }
  for (std::size_t k = 0; k < rig.size(); ++k)
    EXPECT_LT(CentreDistance(r.cameras[k], rig[k]), 1e-6);
}

TEST(RigCalibration, BringsAPerturbedRigBackToTheTrueOne) {
  // 400 frames at 0.2 px noise; the seven free cameras 2 cm and 0.3 degrees off at the start.
  const std::vector<CameraCalibration> truth = TrueRig();
  core::Rng rng(2);
  const auto observations = Observe(truth, 400, 0.2, rng);
  const auto start = Perturbed(truth, 0.02, 0.3 * M_PI / 180.0, rng);
  RigCalibrationSettings settings;
  settings.fixed_cameras = {0, 1};
  const RigCalibrationResult r = CalibrateRig(start, observations, settings);
  EXPECT_EQ(r.frames, 400u);
  double largest_shift = 0.0;
  double largest_turn = 0.0;
  for (std::size_t k = 0; k < truth.size(); ++k) {
    // Millimetres and hundredths of a degree from 0.2 px noise on a few hundred observations
    // per camera.
    const double shift = CentreDistance(r.cameras[k], truth[k]);
    const double turn = RotationAngle(r.cameras[k], truth[k]);
    EXPECT_LT(shift, 3e-3) << k;
    EXPECT_LT(turn, 0.02 * M_PI / 180.0) << k;
    largest_shift = std::max(largest_shift, shift);
    largest_turn = std::max(largest_turn, turn);
    const CameraResidual& c = r.residuals[k];
    EXPECT_LT(c.rms_after, 0.3) << k;  // the noise's 0.28 px RMS per pixel (two axes)
    if (k >= 2) {
      EXPECT_GT(c.rms_before, 3.0) << k;
    }
  }
  RecordProperty("largest_shift_mm", std::to_string(1e3 * largest_shift));
  RecordProperty("largest_turn_deg", std::to_string(largest_turn * 180.0 / M_PI));
}

TEST(RigCalibration, RefinesIntrinsicsAndIgnoresWrongDetections) {
  std::vector<CameraCalibration> truth = TrueRig();
  core::Rng rng(3);
  auto observations = Observe(truth, 400, 0.2, rng);
  // 2 % of the detections are something else, anywhere on the image.
  for (std::size_t i = 0; i < observations.size(); i += 50) {
    observations[i].u = rng.Uniform(0.0, 1439.0);
    observations[i].v = rng.Uniform(0.0, 1079.0);
  }
  std::vector<CameraCalibration> start = Perturbed(truth, 0.01, 0.1 * M_PI / 180.0, rng);
  start[4].camera_matrix(0, 0) *= 1.01;  // a focal length 1 % off
  start[4].camera_matrix(1, 1) *= 1.01;
  RigCalibrationSettings settings;
  settings.fixed_cameras = {0, 1};
  settings.intrinsics = true;
  const RigCalibrationResult r = CalibrateRig(start, observations, settings);
  EXPECT_NEAR(r.cameras[4].camera_matrix(0, 0) / truth[4].camera_matrix(0, 0), 1.0, 2e-3);
  for (std::size_t k = 0; k < truth.size(); ++k)
    EXPECT_LT(CentreDistance(r.cameras[k], truth[k]), 1e-2) << k;
}

TEST(RigCalibration, RefusesWhatCannotFixTheFrameOrHasTooFewFrames) {
  const std::vector<CameraCalibration> rig = TrueRig();
  core::Rng rng(4);
  const auto observations = Observe(rig, 50, 0.1, rng);
  RigCalibrationSettings settings;
  settings.fixed_cameras = {0};
  EXPECT_THROW(CalibrateRig(rig, observations, settings), std::invalid_argument);
  settings.fixed_cameras = {0, 42};
  EXPECT_THROW(CalibrateRig(rig, observations, settings), std::invalid_argument);
  settings.fixed_cameras = {0, 1};
  const std::vector<BallObservation> few(observations.begin(), observations.begin() + 20);
  EXPECT_THROW(CalibrateRig(rig, few, settings), std::runtime_error);
}

TEST(BallObservations, RoundTripAndBadFilesNameTheLine) {
  const auto path = TempPath("obs.csv");
  const std::vector<BallObservation> observations = {{0, 3, 100.25, 200.5}, {7, 1, 1.0 / 3.0, 2.0}};
  WriteBallObservations(path, observations);
  const auto back = ReadBallObservations(path);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[1].frame, 7u);
  EXPECT_EQ(back[1].camera_id, 1);
  EXPECT_EQ(back[1].u, 1.0 / 3.0);  // 17 digits: the same double
  std::ofstream(path) << "frame,camera_id,u,v\n1,2,3,4\n1,2,x,4\n";
  try {
    ReadBallObservations(path);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr(path.string() + ":3:"));
  }
  std::ofstream(path) << "u,v\n";
  EXPECT_THROW(ReadBallObservations(path), std::runtime_error);
  std::ofstream(path) << "frame,camera_id,u,v\n1,2,3,4,5\n";
  EXPECT_THROW(ReadBallObservations(path), std::runtime_error);
  std::filesystem::remove(path);
  EXPECT_THROW(ReadBallObservations(path), std::runtime_error);
}

}  // namespace
}  // namespace ace::perception
