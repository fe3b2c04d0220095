// A calibrated camera of the ball-triangulation rig (issue 4): OpenCV's pinhole model with its
// five-coefficient radial-tangential distortion (k1, k2, p1, p2, k3) and the camera's pose, and
// its calibration file, an OpenCV FileStorage YAML (docs/perception.md gives the keys).
//
//   x_c = R x_w + t                      world (docs/architecture.md's frame) to camera
//   (a, b) = (x_c / z_c, y_c / z_c)      normalised coordinates, z_c > 0 in front of the camera
//   r^2 = a^2 + b^2,  s = 1 + k1 r^2 + k2 r^4 + k3 r^6
//   a' = a s + 2 p1 a b + p2 (r^2 + 2 a^2),  b' = b s + p1 (r^2 + 2 b^2) + 2 p2 a b
//   (u, v) = (fx a' + cx, fy b' + cy)    pixels, (0, 0) the centre of the top-left pixel
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace ace::perception {

struct CameraCalibration {
  int id = 0;
  std::string name;  // e.g. "cam0"
  int width = 0;     // [px]
  int height = 0;
  Eigen::Matrix3d camera_matrix = Eigen::Matrix3d::Identity();  // [fx 0 cx; 0 fy cy; 0 0 1]
  std::array<double, 5> distortion{};                           // k1, k2, p1, p2, k3
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();       // R: world to camera
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();        // t: world to camera [m]
};

// The rotation R (world to camera) of a camera at `centre` whose optical axis points at `target`,
// level: the image's x axis horizontal, its y axis pointing down as far as the axis allows. The
// axis must not be vertical.
Eigen::Matrix3d LookAtRotation(const Eigen::Vector3d& centre, const Eigen::Vector3d& target);

// Why a calibration cannot be used, or an empty string: positive focal lengths, a principal
// point inside the image, a positive image size, finite numbers, R a rotation to 1e-9, and a
// distortion that stays one-to-one over the image (its radial factor positive and increasing in
// r out to the image's corners).
std::string CheckCalibration(const CameraCalibration& calibration);

class CameraModel {
 public:
  // Throws std::invalid_argument with CheckCalibration's reason.
  explicit CameraModel(const CameraCalibration& calibration);

  const CameraCalibration& calibration() const { return calibration_; }
  // The optical centre in the world, -R' t.
  const Eigen::Vector3d& centre() const { return centre_; }

  // A world point in the camera's frame.
  Eigen::Vector3d ToCamera(const Eigen::Vector3d& world) const;
  // The pixel of a world point; none for a point not in front of the camera (z_c <= 0) or
  // outside the range where the distortion is checked to be one-to-one (a normalised radius of
  // twice the image corners'): a polynomial distortion folds far points back into the image.
  std::optional<Eigen::Vector2d> Project(const Eigen::Vector3d& world) const;
  // Normalised coordinates to pixels through the distortion, and back: Undistort inverts
  // Distort by Newton's method on the two equations (to 1e-12 of the normalised coordinates
  // over the image, where the distortion is one-to-one).
  Eigen::Vector2d Distort(const Eigen::Vector2d& normalised) const;
  Eigen::Vector2d Undistort(const Eigen::Vector2d& pixel) const;
  // d(pixel) / d(normalised) of Distort at normalised coordinates.
  Eigen::Matrix2d DistortionJacobian(const Eigen::Vector2d& normalised) const;
  // Project with d(pixel) / d(world point); false (outputs untouched) where Project has none.
  bool ProjectWithJacobian(const Eigen::Vector3d& world, Eigen::Vector2d& pixel,
                           Eigen::Matrix<double, 2, 3>& jacobian) const;
  // The unit direction, in the world, of the ray from the centre through a pixel.
  Eigen::Vector3d Ray(const Eigen::Vector2d& pixel) const;
  // Whether a pixel lies on the image: -0.5 <= u < width - 0.5, likewise v.
  bool InImage(const Eigen::Vector2d& pixel) const;

 private:
  CameraCalibration calibration_;
  Eigen::Vector3d centre_;
  double max_normalised_radius2_ = 0.0;
};

// Reads a calibration file. Throws std::runtime_error naming the file, the key and what was
// expected (a missing key, a matrix of the wrong size, an unusable calibration), or OpenCV's own
// parse error with the file's name.
CameraCalibration ReadCalibration(const std::filesystem::path& path);
// Reads every `cam*.yaml` of a directory (a rig), ordered by camera id. Throws
// std::runtime_error naming the directory when it has none or two share an id, and as
// ReadCalibration for a bad file.
std::vector<CameraCalibration> ReadRigCalibrations(const std::filesystem::path& directory);
// Writes one (OpenCV FileStorage YAML; the same keys ReadCalibration reads). Throws
// std::runtime_error when the file cannot be written.
void WriteCalibration(const std::filesystem::path& path, const CameraCalibration& calibration);

}  // namespace ace::perception
