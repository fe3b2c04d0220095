// The camera model against OpenCV's own projection and undistortion (calib3d, an independent
// implementation of the same model), and its calibration files: round trip and bad files.
#include "ace/perception/camera_model.hpp"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "ace/core/random.hpp"

namespace ace::perception {
namespace {

using ::testing::HasSubstr;

std::filesystem::path TempPath(const std::string& name) {
  // The process id keeps concurrent test runs (Release and sanitizer trees) apart.
  return std::filesystem::temp_directory_path() /
         ("ace_camera_model_" + std::to_string(::getpid()) + "_" + name);
}

// A 1440 x 1080 camera at `centre` looking at `target` (image y down, toward the world's -z),
// with a moderate lens distortion.
CameraCalibration Camera(const Eigen::Vector3d& centre, const Eigen::Vector3d& target,
                         std::array<double, 5> distortion = {-0.12, 0.05, 0.0008, -0.0005, -0.01}) {
  CameraCalibration c;
  c.id = 3;
  c.name = "cam3";
  c.width = 1440;
  c.height = 1080;
  c.camera_matrix << 1800.0, 0.0, 721.3, 0.0, 1795.0, 538.9, 0.0, 0.0, 1.0;
  c.distortion = distortion;
  c.rotation = LookAtRotation(centre, target);
  c.translation = -c.rotation * centre;
  return c;
}

cv::Mat ToCv(const Eigen::MatrixXd& m) {
  cv::Mat out(static_cast<int>(m.rows()), static_cast<int>(m.cols()), CV_64F);
  for (int i = 0; i < m.rows(); ++i)
    for (int j = 0; j < m.cols(); ++j)
      out.at<double>(i, j) = m(i, j);
  return out;
}

TEST(CameraModel, ProjectsAsOpenCvsProjectPoints) {
  const CameraModel camera(Camera({-4.0, 3.5, 2.6}, {0.0, 0.0, 0.9}));
  core::Rng rng(41);
  std::vector<cv::Point3d> points;
  std::vector<Eigen::Vector2d> ours;
  // Points over and around the table, all in front of the camera, many off the image's edges.
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d p(rng.Uniform(-3.0, 3.0), rng.Uniform(-1.5, 1.5), rng.Uniform(0.7, 2.0));
    const auto pixel = camera.Project(p);
    ASSERT_TRUE(pixel.has_value());
    points.emplace_back(p.x(), p.y(), p.z());
    ours.push_back(*pixel);
  }
  cv::Mat rvec;
  cv::Rodrigues(ToCv(camera.calibration().rotation), rvec);
  const auto& d = camera.calibration().distortion;
  std::vector<cv::Point2d> theirs;
  cv::projectPoints(points, rvec, ToCv(camera.calibration().translation),
                    ToCv(camera.calibration().camera_matrix),
                    cv::Mat(std::vector<double>(d.begin(), d.end())), theirs);
  double largest = 0.0;
  int in_image = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    largest = std::max(largest, (ours[i] - Eigen::Vector2d(theirs[i].x, theirs[i].y)).norm());
    in_image += camera.InImage(ours[i]);
  }
  EXPECT_LT(largest, 1e-8);  // pixels (Rodrigues' round trip is the larger part)
  EXPECT_GT(in_image, 1000);
}

TEST(CameraModel, UndistortInvertsDistortAndAgreesWithOpenCv) {
  const CameraModel camera(Camera({-4.0, 3.5, 2.6}, {0.0, 0.0, 0.9}));
  std::vector<cv::Point2d> pixels;
  double round_trip = 0.0;
  std::vector<Eigen::Vector2d> ours;
  for (double u = -0.5; u <= 1439.5; u += 63.9) {
    for (double v = -0.5; v <= 1079.5; v += 47.3) {
      const Eigen::Vector2d n = camera.Undistort({u, v});
      round_trip = std::max(round_trip, (camera.Distort(n) - Eigen::Vector2d(u, v)).norm());
      pixels.emplace_back(u, v);
      ours.push_back(n);
    }
  }
  EXPECT_LT(round_trip, 1e-9);  // pixels
  // OpenCV's fixed-point iteration, run long enough to converge.
  const auto& d = camera.calibration().distortion;
  std::vector<cv::Point2d> theirs;
  cv::undistortPoints(
      pixels, theirs, ToCv(camera.calibration().camera_matrix),
      cv::Mat(std::vector<double>(d.begin(), d.end())), cv::noArray(), cv::noArray(),
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 500, 1e-15));
  double largest = 0.0;
  for (std::size_t i = 0; i < pixels.size(); ++i)
    largest = std::max(largest, (ours[i] - Eigen::Vector2d(theirs[i].x, theirs[i].y)).norm());
  EXPECT_LT(largest, 1e-9);  // normalised coordinates
}

TEST(CameraModel, RaysGoThroughThePointsThatProjectToTheirPixels) {
  const CameraModel camera(Camera({5.0, -3.0, 3.0}, {0.5, 0.2, 0.8}));
  core::Rng rng(5);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d p(rng.Uniform(-2.0, 2.0), rng.Uniform(-1.0, 1.0), rng.Uniform(0.8, 1.8));
    const Eigen::Vector3d ray = camera.Ray(*camera.Project(p));
    EXPECT_NEAR(ray.norm(), 1.0, 1e-15);
    EXPECT_LT((ray - (p - camera.centre()).normalized()).norm(), 1e-12) << i;
  }
  EXPECT_LT((camera.ToCamera(camera.centre())).norm(), 1e-12);
  // Far off the axis the polynomial folds back into the image (this lens maps normalised radius
  // 2.4 to 0.14, near the image's middle): outside the checked range (1.0 here), no pixel.
  const CameraCalibration& c = camera.calibration();
  const Eigen::Vector3d far_off_axis =
      c.rotation.transpose() * (Eigen::Vector3d(2.4, 0.0, 1.0) - c.translation);
  EXPECT_FALSE(camera.Project(far_off_axis).has_value());
  EXPECT_TRUE(camera.InImage(camera.Distort({2.4, 0.0})));
  // Behind the camera: no pixel.
  EXPECT_FALSE(camera.Project(camera.centre() - (Eigen::Vector3d(0.5, 0.2, 0.8) - camera.centre()))
                   .has_value());
}

TEST(CameraModel, ProjectionJacobianMatchesCentralDifferences) {
  const CameraModel camera(Camera({5.0, -3.0, 3.0}, {0.5, 0.2, 0.8}));
  core::Rng rng(6);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d p(rng.Uniform(-2.0, 2.0), rng.Uniform(-1.0, 1.0), rng.Uniform(0.8, 1.8));
    Eigen::Vector2d pixel;
    Eigen::Matrix<double, 2, 3> jacobian;
    ASSERT_TRUE(camera.ProjectWithJacobian(p, pixel, jacobian));
    EXPECT_EQ(pixel, *camera.Project(p));
    // Central differences with a 1e-5 m step are exact to about 1e-6 px/m here (the third
    // derivative of the projection over h^2), against entries of about 300 px/m.
    const double h = 1e-5;
    for (int axis = 0; axis < 3; ++axis) {
      const Eigen::Vector3d dp = h * Eigen::Vector3d::Unit(axis);
      const Eigen::Vector2d numeric = (*camera.Project(p + dp) - *camera.Project(p - dp)) / (2 * h);
      EXPECT_LT((jacobian.col(axis) - numeric).norm(), 1e-4) << i << " axis " << axis;
    }
  }
  Eigen::Vector2d pixel(1.0, 2.0);
  Eigen::Matrix<double, 2, 3> jacobian = Eigen::Matrix<double, 2, 3>::Constant(7.0);
  EXPECT_FALSE(camera.ProjectWithJacobian(
      camera.centre() - (Eigen::Vector3d(0.5, 0.2, 0.8) - camera.centre()), pixel, jacobian));
  EXPECT_EQ(pixel, Eigen::Vector2d(1.0, 2.0));
}

TEST(CameraModel, LookAtPointsTheAxisAtTheTargetWithTheImageUpright) {
  const Eigen::Vector3d centre(-4.0, 3.5, 2.6);
  const Eigen::Vector3d target(0.0, 0.0, 0.9);
  const Eigen::Matrix3d r = LookAtRotation(centre, target);
  EXPECT_LT((r * r.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-15);
  EXPECT_NEAR(r.determinant(), 1.0, 1e-15);
  EXPECT_LT((r.row(2).transpose() - (target - centre).normalized()).norm(), 1e-15);
  EXPECT_NEAR(r(0, 2), 0.0, 1e-15);  // the image's x axis is horizontal
  EXPECT_LT(r(1, 2), 0.0);           // its y axis points down
  // The target projects to the principal point; a point above it, above it in the image.
  const CameraModel camera(Camera(centre, target));
  const Eigen::Vector2d at = *camera.Project(target);
  EXPECT_LT((at - Eigen::Vector2d(721.3, 538.9)).norm(), 1e-9);
  EXPECT_LT(camera.Project(target + Eigen::Vector3d(0.0, 0.0, 0.3))->y(), at.y());
}

TEST(CameraModel, RefusesIdsAndSizesTheMaskPacketCannotCarry) {
  CameraCalibration c = Camera({5.0, -3.0, 3.0}, {0.5, 0.2, 0.8});
  c.id = 65536;
  EXPECT_THAT(CheckCalibration(c), HasSubstr("camera id"));
  c.id = -1;
  EXPECT_THAT(CheckCalibration(c), HasSubstr("camera id"));
  c.id = 65535;
  EXPECT_EQ(CheckCalibration(c), "");
}

TEST(CameraModel, RefusesUnusableCalibrations) {
  const CameraCalibration good = Camera({-4.0, 3.5, 2.6}, {0.0, 0.0, 0.9});
  EXPECT_EQ(CheckCalibration(good), "");
  CameraCalibration c = good;
  c.camera_matrix(0, 0) = -1.0;
  EXPECT_THAT(CheckCalibration(c), HasSubstr("camera matrix"));
  c = good;
  c.camera_matrix(0, 2) = 2000.0;
  EXPECT_THAT(CheckCalibration(c), HasSubstr("principal point"));
  c = good;
  c.rotation(0, 0) += 1e-6;
  EXPECT_THAT(CheckCalibration(c), HasSubstr("rotation"));
  c = good;
  c.rotation = -good.rotation;  // orthogonal, but a reflection
  EXPECT_THAT(CheckCalibration(c), HasSubstr("rotation"));
  c = good;
  c.width = 0;
  EXPECT_THAT(CheckCalibration(c), HasSubstr("image size"));
  c = good;
  c.translation.x() = std::nan("");
  EXPECT_THAT(CheckCalibration(c), HasSubstr("not finite"));
  c = good;
  c.distortion = {-0.9, 0.0, 0.0, 0.0, 0.0};  // folds back inside the image
  EXPECT_THAT(CheckCalibration(c), HasSubstr("one-to-one"));
  EXPECT_THROW(CameraModel{c}, std::invalid_argument);
}

TEST(CalibrationFile, RoundTripsThroughOpenCvFileStorage) {
  const CameraCalibration c = Camera({-4.0, 3.5, 2.6}, {0.0, 0.0, 0.9});
  const auto path = TempPath("round_trip.yaml");
  WriteCalibration(path, c);
  // A real OpenCV file: OpenCV reads it back by itself.
  {
    cv::FileStorage fs(path.string(), cv::FileStorage::READ);
    ASSERT_TRUE(fs.isOpened());
    cv::Mat k;
    fs["camera_matrix"] >> k;
    EXPECT_EQ(k.at<double>(0, 0), 1800.0);
  }
  const CameraCalibration read = ReadCalibration(path);
  EXPECT_EQ(read.id, c.id);
  EXPECT_EQ(read.name, c.name);
  EXPECT_EQ(read.width, c.width);
  EXPECT_EQ(read.height, c.height);
  EXPECT_LT((read.camera_matrix - c.camera_matrix).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((read.rotation - c.rotation).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((read.translation - c.translation).cwiseAbs().maxCoeff(), 1e-15);
  for (std::size_t i = 0; i < 5; ++i)
    EXPECT_NEAR(read.distortion[i], c.distortion[i], 1e-17);
  std::filesystem::remove(path);
}

// Writes `text` to a file and returns ReadCalibration's error.
std::string ReadError(const std::string& name, const std::string& text) {
  const auto path = TempPath(name);
  std::ofstream(path) << text;
  std::string message;
  try {
    ReadCalibration(path);
  } catch (const std::runtime_error& e) {
    message = e.what();
  }
  std::filesystem::remove(path);
  return message;
}

TEST(CalibrationFile, BadFilesNameTheFileTheKeyAndWhatWasExpected) {
  // A valid file to break one key at a time.
  const auto good_path = TempPath("good.yaml");
  WriteCalibration(good_path, Camera({-4.0, 3.5, 2.6}, {0.0, 0.0, 0.9}));
  std::string good;
  {
    std::ifstream in(good_path);
    good.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  std::filesystem::remove(good_path);
  const auto without = [&good](const std::string& key) {
    const std::size_t at = good.find(key + ":");
    std::string text = good;
    text.replace(at, key.size(), "unused_" + key);
    return text;
  };
  std::string e = ReadError("no_matrix.yaml", without("camera_matrix"));
  EXPECT_THAT(e, HasSubstr("no_matrix.yaml"));
  EXPECT_THAT(e, HasSubstr("'camera_matrix': missing (expected a 3 x 3 !!opencv-matrix)"));
  e = ReadError("no_width.yaml", without("image_width"));
  EXPECT_THAT(e, HasSubstr("'image_width': missing (expected an integer)"));
  // A 3 x 1 translation where the rotation should be.
  std::string text = good;
  const std::size_t rotation = text.find("rotation:");
  const std::size_t translation = text.find("translation:");
  text.replace(rotation, translation - rotation,
               text.substr(translation, text.size() - translation)
                   .replace(0, std::string("translation").size(), "rotation"));
  e = ReadError("bad_rotation.yaml", text);
  EXPECT_THAT(e, HasSubstr("'rotation': expected a 3 x 3 !!opencv-matrix, found 3 x 1"));
  e = ReadError("name_number.yaml", good.replace(good.find("cam3"), 4, "17"));
  EXPECT_THAT(e, HasSubstr("'camera_name': expected a string"));
  e = ReadError("garbage.yaml", "%YAML:1.0\ncamera_matrix: [1, 2\n");
  EXPECT_THAT(e, HasSubstr("garbage.yaml"));
  EXPECT_FALSE(e.empty());
  e = ReadError("empty.yaml", "");
  EXPECT_THAT(e, HasSubstr("empty.yaml"));
  // Readable but unusable: the check's reason with the file's name.
  CameraCalibration flipped = Camera({-4.0, 3.5, 2.6}, {0.0, 0.0, 0.9});
  flipped.rotation = -flipped.rotation;
  const auto flipped_path = TempPath("flipped.yaml");
  WriteCalibration(flipped_path, flipped);
  try {
    ReadCalibration(flipped_path);
    ADD_FAILURE() << "a reflection was read as a rotation";
  } catch (const std::runtime_error& error) {
    EXPECT_THAT(error.what(), HasSubstr("flipped.yaml: rotation"));
  }
  std::filesystem::remove(flipped_path);
  EXPECT_THROW(ReadCalibration(TempPath("does_not_exist.yaml")), std::runtime_error);
}

}  // namespace
}  // namespace ace::perception
