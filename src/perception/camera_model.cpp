// The camera model and its calibration files; the model's equations are in the header.
#include "ace/perception/camera_model.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <opencv2/core.hpp>

namespace ace::perception {
namespace {

bool AllFinite(const CameraCalibration& c) {
  bool finite = c.camera_matrix.allFinite() && c.rotation.allFinite() && c.translation.allFinite();
  for (const double k : c.distortion)
    finite = finite && std::isfinite(k);
  return finite;
}

// d(rho)/dr for the radial map rho(r) = r (1 + k1 r^2 + k2 r^4 + k3 r^6).
double RadialSlope(const std::array<double, 5>& k, double r) {
  const double r2 = r * r;
  return 1.0 + r2 * (3.0 * k[0] + r2 * (5.0 * k[1] + r2 * 7.0 * k[4]));
}

// d(a', b') / d(a, b) of the distortion equations at normalised coordinates (a, b).
Eigen::Matrix2d NormalisedDistortionJacobian(const std::array<double, 5>& d, double a, double b) {
  const auto& [k1, k2, p1, p2, k3] = d;
  const double r2 = a * a + b * b;
  const double s = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double ds = k1 + r2 * (2.0 * k2 + r2 * 3.0 * k3);  // ds / d(r^2)
  Eigen::Matrix2d j;
  j(0, 0) = s + 2.0 * a * a * ds + 2.0 * p1 * b + 6.0 * p2 * a;
  j(0, 1) = 2.0 * a * b * ds + 2.0 * p1 * a + 2.0 * p2 * b;
  j(1, 0) = j(0, 1);
  j(1, 1) = s + 2.0 * b * b * ds + 6.0 * p1 * b + 2.0 * p2 * a;
  return j;
}

// The normalised radius out to which a camera's model is used: twice that of the image's corners
// without distortion.
double NormalisedRange(const CameraCalibration& c) {
  const Eigen::Matrix3d& k = c.camera_matrix;
  double corner = 0.0;
  for (const double u : {-0.5, c.width - 0.5}) {
    for (const double v : {-0.5, c.height - 0.5})
      corner = std::max(corner, std::hypot((u - k(0, 2)) / k(0, 0), (v - k(1, 2)) / k(1, 1)));
  }
  return 2.0 * corner;
}

}  // namespace

Eigen::Matrix3d LookAtRotation(const Eigen::Vector3d& centre, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - centre).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  Eigen::Matrix3d r;
  r.row(0) = x.transpose();
  r.row(1) = z.cross(x).transpose();  // (down: z x (z x up) is -up's part across the axis)
  r.row(2) = z.transpose();
  return r;
}

std::string CheckCalibration(const CameraCalibration& c) {
  std::ostringstream why;
  if (!AllFinite(c)) return "a number that is not finite";
  if (c.width <= 0 || c.height <= 0 || c.width > 65535 || c.height > 65535) {
    why << "image size " << c.width << " x " << c.height
        << ": expected positive and at most 65535 (the mask packet's 16 bits)";
    return why.str();
  }
  if (c.id < 0 || c.id > 65535) {
    why << "camera id " << c.id << ": expected 0 to 65535 (the mask packet's 16 bits)";
    return why.str();
  }
  const Eigen::Matrix3d& k = c.camera_matrix;
  if (!(k(0, 0) > 0.0 && k(1, 1) > 0.0) || k(0, 1) != 0.0 || k(1, 0) != 0.0 || k(2, 0) != 0.0 ||
      k(2, 1) != 0.0 || k(2, 2) != 1.0) {
    return "camera matrix: expected [fx 0 cx; 0 fy cy; 0 0 1] with fx, fy > 0";
  }
  if (k(0, 2) < 0.0 || k(0, 2) > c.width || k(1, 2) < 0.0 || k(1, 2) > c.height) {
    why << "principal point (" << k(0, 2) << ", " << k(1, 2) << "): expected inside the " << c.width
        << " x " << c.height << " image";
    return why.str();
  }
  const double orthogonality =
      (c.rotation.transpose() * c.rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orthogonality > 1e-9 || std::abs(c.rotation.determinant() - 1.0) > 1e-9) {
    return "rotation: expected a rotation matrix (R'R = I and det R = 1 to 1e-9)";
  }
  // One-to-one: the radial map must keep increasing out to the model's range, twice the image
  // corners' normalised radius without distortion. That covers the corners' true radius for any
  // distortion that does not pull the corners in to half their radius (an assumption, not a
  // measurement: the placed rig has no distortion).
  const double range = NormalisedRange(c);
  constexpr int kSamples = 256;
  for (int i = 0; i <= kSamples; ++i) {
    const double r = range * i / kSamples;
    if (!(RadialSlope(c.distortion, r) > 0.0)) {
      why << "distortion: the radial map stops increasing at normalised radius " << r
          << " (the image's corners are at " << range / 2.0
          << "): expected one-to-one over the image";
      return why.str();
    }
  }
  return {};
}

CameraModel::CameraModel(const CameraCalibration& calibration) : calibration_(calibration) {
  const std::string why = CheckCalibration(calibration);
  if (!why.empty()) {
    throw std::invalid_argument("camera " + calibration.name + " (id " +
                                std::to_string(calibration.id) + "): " + why);
  }
  centre_ = -calibration_.rotation.transpose() * calibration_.translation;
  const double range = NormalisedRange(calibration_);
  max_normalised_radius2_ = range * range;
}

Eigen::Vector3d CameraModel::ToCamera(const Eigen::Vector3d& world) const {
  return calibration_.rotation * world + calibration_.translation;
}

std::optional<Eigen::Vector2d> CameraModel::Project(const Eigen::Vector3d& world) const {
  const Eigen::Vector3d c = ToCamera(world);
  if (!(c.z() > 0.0)) return std::nullopt;
  const Eigen::Vector2d n = c.head<2>() / c.z();
  if (!(n.squaredNorm() <= max_normalised_radius2_)) return std::nullopt;
  return Distort(n);
}

Eigen::Vector2d CameraModel::Distort(const Eigen::Vector2d& n) const {
  const auto& [k1, k2, p1, p2, k3] = calibration_.distortion;
  const double a = n.x();
  const double b = n.y();
  const double r2 = a * a + b * b;
  const double s = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double ad = a * s + 2.0 * p1 * a * b + p2 * (r2 + 2.0 * a * a);
  const double bd = b * s + p1 * (r2 + 2.0 * b * b) + 2.0 * p2 * a * b;
  const Eigen::Matrix3d& k = calibration_.camera_matrix;
  return {k(0, 0) * ad + k(0, 2), k(1, 1) * bd + k(1, 2)};
}

Eigen::Vector2d CameraModel::Undistort(const Eigen::Vector2d& pixel) const {
  const auto& [k1, k2, p1, p2, k3] = calibration_.distortion;
  const Eigen::Matrix3d& k = calibration_.camera_matrix;
  const Eigen::Vector2d target((pixel.x() - k(0, 2)) / k(0, 0), (pixel.y() - k(1, 2)) / k(1, 1));
  // Without distortion the target is the answer (Newton's first step from it would be zero):
  // the rendered masks undistort every pixel of the ball's box.
  if (k1 == 0.0 && k2 == 0.0 && p1 == 0.0 && p2 == 0.0 && k3 == 0.0) return target;
  // Newton on D(a, b) = target from the distorted point itself.
  Eigen::Vector2d n = target;
  for (int iteration = 0; iteration < 30; ++iteration) {
    const double a = n.x();
    const double b = n.y();
    const double r2 = a * a + b * b;
    const double s = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const Eigen::Vector2d residual(a * s + 2.0 * p1 * a * b + p2 * (r2 + 2.0 * a * a) - target.x(),
                                   b * s + p1 * (r2 + 2.0 * b * b) + 2.0 * p2 * a * b - target.y());
    const Eigen::Matrix2d jacobian = NormalisedDistortionJacobian(calibration_.distortion, a, b);
    const Eigen::Vector2d step = jacobian.inverse() * residual;
    n -= step;
    if (step.norm() <= 1e-15 * (1.0 + n.norm())) break;
  }
  return n;
}

Eigen::Matrix2d CameraModel::DistortionJacobian(const Eigen::Vector2d& normalised) const {
  const Eigen::Matrix3d& k = calibration_.camera_matrix;
  return Eigen::Vector2d(k(0, 0), k(1, 1)).asDiagonal() *
         NormalisedDistortionJacobian(calibration_.distortion, normalised.x(), normalised.y());
}

bool CameraModel::ProjectWithJacobian(const Eigen::Vector3d& world, Eigen::Vector2d& pixel,
                                      Eigen::Matrix<double, 2, 3>& jacobian) const {
  const Eigen::Vector3d c = ToCamera(world);
  if (!(c.z() > 0.0)) return false;
  const Eigen::Vector2d n = c.head<2>() / c.z();  // (as Project, for the same bits)
  if (!(n.squaredNorm() <= max_normalised_radius2_)) return false;
  const double inverse_z = 1.0 / c.z();
  pixel = Distort(n);
  // d n / d c = [1/z 0 -a/z; 0 1/z -b/z], and d c / d world = R.
  Eigen::Matrix<double, 2, 3> dn_dc;
  dn_dc << inverse_z, 0.0, -n.x() * inverse_z, 0.0, inverse_z, -n.y() * inverse_z;
  jacobian = DistortionJacobian(n) * dn_dc * calibration_.rotation;
  return true;
}

Eigen::Vector3d CameraModel::Ray(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d n = Undistort(pixel);
  return (calibration_.rotation.transpose() * Eigen::Vector3d(n.x(), n.y(), 1.0)).normalized();
}

bool CameraModel::InImage(const Eigen::Vector2d& pixel) const {
  return pixel.x() >= -0.5 && pixel.x() < calibration_.width - 0.5 && pixel.y() >= -0.5 &&
         pixel.y() < calibration_.height - 0.5;
}

namespace {

// The keys of a calibration file (docs/perception.md).
constexpr const char* kId = "camera_id";
constexpr const char* kName = "camera_name";
constexpr const char* kWidth = "image_width";
constexpr const char* kHeight = "image_height";
constexpr const char* kCameraMatrix = "camera_matrix";
constexpr const char* kDistortion = "distortion_coefficients";
constexpr const char* kRotation = "rotation";
constexpr const char* kTranslation = "translation";

[[noreturn]] void Fail(const std::filesystem::path& path, const std::string& key,
                       const std::string& what) {
  throw std::runtime_error(path.string() + ": key '" + key + "': " + what);
}

cv::FileNode Required(const cv::FileStorage& fs, const std::filesystem::path& path, const char* key,
                      const std::string& expected) {
  const cv::FileNode node = fs[key];
  if (node.empty()) Fail(path, key, "missing (expected " + expected + ")");
  return node;
}

int ReadInt(const cv::FileStorage& fs, const std::filesystem::path& path, const char* key) {
  const cv::FileNode node = Required(fs, path, key, "an integer");
  if (!node.isInt()) Fail(path, key, "expected an integer");
  return static_cast<int>(node);
}

// A rows x cols matrix (an !!opencv-matrix of any numeric type, converted to double).
Eigen::MatrixXd ReadMatrix(const cv::FileStorage& fs, const std::filesystem::path& path,
                           const char* key, int rows, int cols) {
  const std::string expected =
      "a " + std::to_string(rows) + " x " + std::to_string(cols) + " !!opencv-matrix";
  const cv::FileNode node = Required(fs, path, key, expected);
  cv::Mat mat;
  try {
    node >> mat;
  } catch (const cv::Exception&) {
    Fail(path, key, "expected " + expected);
  }
  if (mat.rows != rows || mat.cols != cols || mat.channels() != 1) {
    Fail(path, key,
         "expected " + expected + ", found " + std::to_string(mat.rows) + " x " +
             std::to_string(mat.cols) + (mat.channels() != 1 ? " with several channels" : ""));
  }
  cv::Mat as_double;
  mat.convertTo(as_double, CV_64F);
  Eigen::MatrixXd out(rows, cols);
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j)
      out(i, j) = as_double.at<double>(i, j);
  }
  return out;
}

cv::Mat ToCv(const Eigen::MatrixXd& m) {
  cv::Mat out(static_cast<int>(m.rows()), static_cast<int>(m.cols()), CV_64F);
  for (int i = 0; i < m.rows(); ++i) {
    for (int j = 0; j < m.cols(); ++j)
      out.at<double>(i, j) = m(i, j);
  }
  return out;
}

}  // namespace

CameraCalibration ReadCalibration(const std::filesystem::path& path) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) {
    throw std::runtime_error(path.string() + ": no such file");  // (before OpenCV logs it)
  }
  cv::FileStorage fs;
  try {
    if (!fs.open(path.string(), cv::FileStorage::READ)) {
      throw std::runtime_error(path.string() + ": cannot be opened");
    }
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path.string() + ": not an OpenCV FileStorage file: " + e.what());
  }
  CameraCalibration c;
  c.id = ReadInt(fs, path, kId);
  const cv::FileNode name = Required(fs, path, kName, "a string");
  if (!name.isString()) Fail(path, kName, "expected a string");
  c.name = static_cast<std::string>(name);
  c.width = ReadInt(fs, path, kWidth);
  c.height = ReadInt(fs, path, kHeight);
  c.camera_matrix = ReadMatrix(fs, path, kCameraMatrix, 3, 3);
  const Eigen::MatrixXd distortion = ReadMatrix(fs, path, kDistortion, 1, 5);
  for (int i = 0; i < 5; ++i)
    c.distortion[static_cast<std::size_t>(i)] = distortion(0, i);
  c.rotation = ReadMatrix(fs, path, kRotation, 3, 3);
  c.translation = ReadMatrix(fs, path, kTranslation, 3, 1);
  const std::string why = CheckCalibration(c);
  if (!why.empty()) throw std::runtime_error(path.string() + ": " + why);
  return c;
}

std::vector<CameraCalibration> ReadRigCalibrations(const std::filesystem::path& directory) {
  std::vector<std::filesystem::path> files;
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(directory, error)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_regular_file() && name.rfind("cam", 0) == 0 &&
        entry.path().extension() == ".yaml") {
      files.push_back(entry.path());
    }
  }
  if (error) throw std::runtime_error(directory.string() + ": cannot be read: " + error.message());
  if (files.empty())
    throw std::runtime_error(directory.string() + ": no cam*.yaml calibration files");
  std::vector<CameraCalibration> rig;
  for (const auto& file : files)
    rig.push_back(ReadCalibration(file));
  std::sort(rig.begin(), rig.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  for (std::size_t i = 1; i < rig.size(); ++i) {
    if (rig[i].id == rig[i - 1].id) {
      throw std::runtime_error(directory.string() + ": cameras " + rig[i - 1].name + " and " +
                               rig[i].name + " share camera_id " + std::to_string(rig[i].id));
    }
  }
  return rig;
}

void WriteCalibration(const std::filesystem::path& path, const CameraCalibration& c) {
  cv::FileStorage fs;
  try {
    if (!fs.open(path.string(), cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML)) {
      throw std::runtime_error(path.string() + ": cannot be written");
    }
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path.string() + ": cannot be written: " + e.what());
  }
  fs << kId << c.id << kName << c.name << kWidth << c.width << kHeight << c.height;
  fs << kCameraMatrix << ToCv(c.camera_matrix);
  Eigen::MatrixXd distortion(1, 5);
  for (int i = 0; i < 5; ++i)
    distortion(0, i) = c.distortion[static_cast<std::size_t>(i)];
  fs << kDistortion << ToCv(distortion);
  fs << kRotation << ToCv(c.rotation) << kTranslation << ToCv(c.translation);
  fs.release();
}

}  // namespace ace::perception
