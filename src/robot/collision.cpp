// Closest distances between capsules, boxes and half-spaces, and the robot's collision model
// posed by its own forward kinematics of the URDF (the link frames, which RobotKinematics does
// not expose; the test checks that the racket pose agrees with RobotKinematics::RacketPose).
#include "ace/robot/collision.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include "ace/core/config.hpp"

namespace ace::robot {
namespace {

constexpr char kRacketLink[] = "racket";
constexpr double kInf = std::numeric_limits<double>::infinity();

// Squared distance from the box-frame point p to the axis-aligned box [-h, h].
double SquaredPointBoxDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& h) {
  double d2 = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double excess = std::abs(p[i]) - h[i];
    if (excess > 0.0) d2 += excess * excess;
  }
  return d2;
}

// max_i(|p_i| - h_i): the negated depth of a point inside the box (<= 0 there).
double InsideDepth(const Eigen::Vector3d& p, const Eigen::Vector3d& h) {
  return (p.cwiseAbs() - h).maxCoeff();
}

struct SegmentBoxResult {
  double t = 0.0;         // parameter of the segment's point
  double distance = 0.0;  // signed: negated depth of that point when it is inside
};

// The segment p0 + t d, t in [0, 1], against the box [-h, h], all in the box frame. Outside:
// the squared distance is convex in t and, between the t where the segment crosses a slab plane
// |p_i| = h_i, a quadratic (each axis contributes nothing or (p_i - bound)^2); its minimum on
// each piece is closed-form, so the result is exact. Touching or inside: the depth function
// max_i(|p_i| - h_i) is the maximum of six linear functions of t, so its minimum is at an end or
// where two of them are equal.
SegmentBoxResult SegmentBox(const Eigen::Vector3d& p0, const Eigen::Vector3d& d,
                            const Eigen::Vector3d& h) {
  std::array<double, 8> ts{};
  int n = 0;
  ts[n++] = 0.0;
  ts[n++] = 1.0;
  for (int i = 0; i < 3; ++i) {
    if (d[i] == 0.0) continue;
    for (const double bound : {-h[i], h[i]}) {
      const double t = (bound - p0[i]) / d[i];
      if (t > 0.0 && t < 1.0) ts[n++] = t;
    }
  }
  // Insertion sort (std::sort on the partly used array trips GCC 12's -Warray-bounds).
  for (int i = 1; i < n; ++i) {
    for (int k = i; k > 0 && ts[k - 1] > ts[k]; --k)
      std::swap(ts[k - 1], ts[k]);
  }
  SegmentBoxResult best{0.0, kInf};
  for (int k = 0; k + 1 < n; ++k) {
    const double t0 = ts[k];
    const double t1 = ts[k + 1];
    const double tm = 0.5 * (t0 + t1);
    double qa = 0.0;
    double qb = 0.0;
    for (int i = 0; i < 3; ++i) {
      const double x = p0[i] + tm * d[i];
      if (x >= -h[i] && x <= h[i]) continue;
      const double e = p0[i] - (x > h[i] ? h[i] : -h[i]);
      qa += d[i] * d[i];
      qb += 2.0 * d[i] * e;
    }
    const double t = qa > 0.0 ? std::clamp(-qb / (2.0 * qa), t0, t1) : t0;
    const double d2 = SquaredPointBoxDistance(p0 + t * d, h);
    if (d2 < best.distance) best = {t, d2};
  }
  // The ends themselves (an interval's quadratic minimum may be clamped to either end already;
  // this covers a degenerate segment and rounding at the breakpoints).
  for (const double t : {0.0, 1.0}) {
    const double d2 = SquaredPointBoxDistance(p0 + t * d, h);
    if (d2 < best.distance) best = {t, d2};
  }
  if (best.distance > 0.0) {
    best.distance = std::sqrt(best.distance);
    return best;
  }
  // The six linear functions s * (p0_i + t d_i) - h_i.
  std::array<double, 6> offset{};
  std::array<double, 6> slope{};
  for (int i = 0; i < 3; ++i) {
    offset[2 * i] = p0[i] - h[i];
    slope[2 * i] = d[i];
    offset[2 * i + 1] = -p0[i] - h[i];
    slope[2 * i + 1] = -d[i];
  }
  SegmentBoxResult deepest{0.0, kInf};
  auto consider = [&](double t) {
    if (!(t >= 0.0 && t <= 1.0)) return;
    const double depth = InsideDepth(p0 + t * d, h);
    if (depth < deepest.distance) deepest = {t, depth};
  };
  consider(0.0);
  consider(1.0);
  for (int j = 0; j < 6; ++j) {
    for (int k = j + 1; k < 6; ++k) {
      const double ds = slope[j] - slope[k];
      if (ds != 0.0) consider((offset[k] - offset[j]) / ds);
    }
  }
  deepest.distance = std::min(deepest.distance, 0.0);
  return deepest;
}

// The point of the box surface nearest to the box-frame point p inside it, and the outward
// normal there (box frame).
std::pair<Eigen::Vector3d, Eigen::Vector3d> NearestFace(const Eigen::Vector3d& p,
                                                        const Eigen::Vector3d& h) {
  Eigen::Index axis = 0;
  (p.cwiseAbs() - h).maxCoeff(&axis);
  const double sign = p[axis] < 0.0 ? -1.0 : 1.0;
  Eigen::Vector3d surface = p;
  surface[axis] = sign * h[axis];
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  normal[axis] = sign;
  return {surface, normal};
}

// A unit vector perpendicular to v (v need not be unit; any direction for v = 0).
Eigen::Vector3d AnyPerpendicular(const Eigen::Vector3d& v) {
  const Eigen::Vector3d other =
      std::abs(v.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d n = v.cross(other);
  return n.norm() > 0.0 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::UnitZ();
}

std::array<Eigen::Vector3d, 8> Corners(const Box& box) {
  std::array<Eigen::Vector3d, 8> corners;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d s((k & 1) ? 1.0 : -1.0, (k & 2) ? 1.0 : -1.0, (k & 4) ? 1.0 : -1.0);
    corners[k] = box.centre + box.rotation * s.cwiseProduct(box.half_extents);
  }
  return corners;
}

// The largest distance over the points of a capsule or box, for a convex distance (to a point or
// a line) given as its square: attained at a capsule's end (plus its radius) or a corner.
template <class SquaredDistance>
double Farthest(const CollisionShape& shape, const SquaredDistance& squared) {
  if (shape.kind == CollisionShape::Kind::kCapsule) {
    return std::sqrt(std::max(squared(shape.capsule.a), squared(shape.capsule.b))) +
           shape.capsule.radius;
  }
  double reach = 0.0;
  for (const Eigen::Vector3d& corner : Corners(shape.box))
    reach = std::max(reach, squared(corner));
  return std::sqrt(reach);
}

// The 12 edges of a box as corner index pairs (corners differ in one bit).
constexpr std::array<std::pair<int, int>, 12> kEdges = {{{0, 1},
                                                         {2, 3},
                                                         {4, 5},
                                                         {6, 7},
                                                         {0, 2},
                                                         {1, 3},
                                                         {4, 6},
                                                         {5, 7},
                                                         {0, 4},
                                                         {1, 5},
                                                         {2, 6},
                                                         {3, 7}}};

// Edges of `a` against box `b`; points as (on a, on b).
ShapeDistance EdgesAgainstBox(const Box& a, const Box& b) {
  const std::array<Eigen::Vector3d, 8> corners = Corners(a);
  ShapeDistance best{kInf, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  for (const auto& [i, j] : kEdges) {
    const ShapeDistance d = Distance(Capsule{corners[i], corners[j], 0.0}, b);
    if (d.distance < best.distance) best = d;
  }
  return best;
}

// GJK (Gilbert, Johnson and Keerthi 1988) on the Minkowski difference of two boxes, with the
// nearest-point routines of Ericson, "Real-Time Collision Detection", 5.1.5 and 5.1.6, for the
// origin. Used for separated boxes, where it needs a handful of support points against the 24
// edge-box distances of the exact method.
struct GjkVertex {
  Eigen::Vector3d w;  // a - b
  Eigen::Vector3d a;  // on the first box
  Eigen::Vector3d b;  // on the second
};

Eigen::Vector3d Support(const Box& box, const Eigen::Vector3d& direction) {
  const Eigen::Vector3d local = box.rotation.transpose() * direction;
  const Eigen::Vector3d corner((local.x() >= 0.0 ? 1.0 : -1.0) * box.half_extents.x(),
                               (local.y() >= 0.0 ? 1.0 : -1.0) * box.half_extents.y(),
                               (local.z() >= 0.0 ? 1.0 : -1.0) * box.half_extents.z());
  return box.centre + box.rotation * corner;
}

// Barycentric weights of the point of triangle abc nearest the origin (Ericson 5.1.5).
std::array<double, 3> NearestInTriangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                        const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a;
  const Eigen::Vector3d ac = c - a;
  const double d1 = -ab.dot(a);
  const double d2 = -ac.dot(a);
  if (d1 <= 0.0 && d2 <= 0.0) return {1.0, 0.0, 0.0};
  const double d3 = -ab.dot(b);
  const double d4 = -ac.dot(b);
  if (d3 >= 0.0 && d4 <= d3) return {0.0, 1.0, 0.0};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    const double t = d1 / (d1 - d3);
    return {1.0 - t, t, 0.0};
  }
  const double d5 = -ab.dot(c);
  const double d6 = -ac.dot(c);
  if (d6 >= 0.0 && d5 <= d6) return {0.0, 0.0, 1.0};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    const double t = d2 / (d2 - d6);
    return {1.0 - t, 0.0, t};
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0) {
    const double t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {0.0, 1.0 - t, t};
  }
  const double scale = 1.0 / (va + vb + vc);
  return {va * scale, vb * scale, vc * scale};
}

// Reduces the simplex to the vertices of its face nearest the origin (their weights in
// `weight`); false if the origin is not outside the tetrahedron (touching, overlapping or
// degenerate: the caller decides otherwise).
bool NearestFaceOfSimplex(std::array<GjkVertex, 4>& simplex, int& size,
                          std::array<double, 4>& weight) {
  std::array<int, 3> face{0, 1, 2};
  std::array<double, 3> w{};
  switch (size) {
    case 1:
      weight[0] = 1.0;
      return true;
    case 2: {
      const Eigen::Vector3d ab = simplex[1].w - simplex[0].w;
      const double along = -simplex[0].w.dot(ab);
      const double length2 = ab.squaredNorm();
      const double t = along <= 0.0 ? 0.0 : along >= length2 ? 1.0 : along / length2;
      w = {1.0 - t, t, 0.0};
      break;
    }
    case 3:
      w = NearestInTriangle(simplex[0].w, simplex[1].w, simplex[2].w);
      break;
    default: {
      // The faces whose plane separates the origin from the opposite vertex; the nearest of them.
      constexpr std::array<std::array<int, 4>, 4> kFaces = {
          {{0, 1, 2, 3}, {0, 1, 3, 2}, {0, 2, 3, 1}, {1, 2, 3, 0}}};
      double best = kInf;
      for (const auto& f : kFaces) {
        const Eigen::Vector3d& a = simplex[static_cast<std::size_t>(f[0])].w;
        const Eigen::Vector3d& b = simplex[static_cast<std::size_t>(f[1])].w;
        const Eigen::Vector3d& c = simplex[static_cast<std::size_t>(f[2])].w;
        const Eigen::Vector3d n = (b - a).cross(c - a);
        if (!(-a.dot(n) * (simplex[static_cast<std::size_t>(f[3])].w - a).dot(n) < 0.0)) continue;
        const std::array<double, 3> fw = NearestInTriangle(a, b, c);
        const double d2 = (fw[0] * a + fw[1] * b + fw[2] * c).squaredNorm();
        if (d2 < best) {
          best = d2;
          face = {f[0], f[1], f[2]};
          w = fw;
        }
      }
      if (best == kInf) return false;
    }
  }
  const int count = std::min(size, 3);
  std::array<GjkVertex, 4> kept;
  int k = 0;
  for (int i = 0; i < count; ++i) {
    if (!(w[static_cast<std::size_t>(i)] > 0.0)) continue;
    kept[static_cast<std::size_t>(k)] =
        simplex[static_cast<std::size_t>(face[static_cast<std::size_t>(i)])];
    weight[static_cast<std::size_t>(k)] = w[static_cast<std::size_t>(i)];
    ++k;
  }
  if (k == 0) return false;  // rounding (NaN weights)
  simplex = kept;
  size = k;
  return true;
}

// The distance of separated boxes by GJK: false where it does not converge to a relative gap
// of kGjkGap between its upper bound |v| and its lower bound v.w / |v| (touching, overlapping,
// rounding); otherwise the lower bound, with the nearest points of the final simplex.
constexpr double kGjkGap = 1e-10;
bool SeparatedBoxDistance(const Box& first, const Box& second, ShapeDistance& out) {
  std::array<GjkVertex, 4> simplex;
  std::array<double, 4> weight{};
  int size = 0;
  Eigen::Vector3d v = first.centre - second.centre;  // a point of the difference
  if (v.squaredNorm() == 0.0) v = Eigen::Vector3d::UnitX();
  double lower = 0.0;
  for (int iteration = 0; iteration < 32; ++iteration) {
    const Eigen::Vector3d a = Support(first, -v);
    const Eigen::Vector3d b = Support(second, v);
    const Eigen::Vector3d w = a - b;
    const double vv = v.squaredNorm();
    const double vw = v.dot(w);
    lower = std::max(lower, vw / std::sqrt(vv));  // the plane normal to v separates by this
    if (size > 0 && vv - vw <= kGjkGap * vv) {
      Eigen::Vector3d pa = Eigen::Vector3d::Zero();
      Eigen::Vector3d pb = Eigen::Vector3d::Zero();
      for (int i = 0; i < size; ++i) {
        pa += weight[static_cast<std::size_t>(i)] * simplex[static_cast<std::size_t>(i)].a;
        pb += weight[static_cast<std::size_t>(i)] * simplex[static_cast<std::size_t>(i)].b;
      }
      out = {lower, pa, pb};
      return lower > 0.0;
    }
    simplex[static_cast<std::size_t>(size++)] = {w, a, b};
    if (!NearestFaceOfSimplex(simplex, size, weight)) return false;
    Eigen::Vector3d next = Eigen::Vector3d::Zero();
    for (int i = 0; i < size; ++i)
      next += weight[static_cast<std::size_t>(i)] * simplex[static_cast<std::size_t>(i)].w;
    // No progress (rounding), or touching: the exact method decides.
    if (!(next.squaredNorm() < vv) && iteration > 0) return false;
    if (!(next.squaredNorm() > 1e-24)) return false;
    v = next;
  }
  return false;
}

[[noreturn]] void Fail(const std::filesystem::path& path, const std::string& what) {
  throw core::ConfigError(path.string() + ": " + what);
}

Eigen::Isometry3d ToIsometry(const urdf::Pose& pose) {
  const urdf::Rotation& r = pose.rotation;
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return t;
}

Eigen::Vector3d ToVector(const std::array<double, 3>& v) {
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

Eigen::Matrix3d FromRpy(const std::array<double, 3>& rpy) {
  return (Eigen::AngleAxisd(rpy[2], Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(rpy[1], Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy[0], Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// One named shape entry: {type: capsule, a, b, radius} or {type: box, centre, rpy,
// half_extents}.
CollisionShape ParseShape(const core::ConfigNode& parent, const std::string& name) {
  const core::ConfigNode node = parent.Child(name);
  const core::NumberRange coordinate = core::NumberRange::Closed(-100.0, 100.0);
  const core::NumberRange size = core::NumberRange::NonNegative(100.0);
  CollisionShape shape;
  shape.name = name;
  if (node.Choice("type", {"capsule", "box"}) == "capsule") {
    shape.kind = CollisionShape::Kind::kCapsule;
    shape.capsule.a = ToVector(node.Vector3("a", coordinate, "m"));
    shape.capsule.b = ToVector(node.Vector3("b", coordinate, "m"));
    shape.capsule.radius = node.Number("radius", size, "m");
  } else {
    shape.kind = CollisionShape::Kind::kBox;
    shape.box.centre = ToVector(node.Vector3("centre", coordinate, "m"));
    shape.box.rotation = FromRpy(node.Vector3("rpy", core::NumberRange::Closed(-7.0, 7.0), "rad"));
    shape.box.half_extents = ToVector(node.Vector3("half_extents", size, "m"));
  }
  node.ExpectNoOtherKeys();
  return shape;
}

// Poses the geometry of `local` into `world` (the same shape); copies no name.
void PoseInto(const CollisionShape& local, const Eigen::Isometry3d& pose, CollisionShape& world) {
  switch (local.kind) {
    case CollisionShape::Kind::kCapsule:
      world.capsule.a = pose * local.capsule.a;
      world.capsule.b = pose * local.capsule.b;
      break;
    case CollisionShape::Kind::kBox:
      world.box.centre = pose * local.box.centre;
      world.box.rotation = pose.linear() * local.box.rotation;
      break;
    case CollisionShape::Kind::kHalfSpace:
      break;
  }
}

ShapeDistance Swapped(ShapeDistance d) {
  std::swap(d.point_a, d.point_b);
  return d;
}

}  // namespace

SegmentParameters ClosestSegmentParameters(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                                           const Eigen::Vector3d& q0, const Eigen::Vector3d& q1) {
  // Ericson 5.1.9 with the degenerate cases; the tolerance only decides which formula applies.
  constexpr double kEpsilon = 1e-18;
  const Eigen::Vector3d d1 = p1 - p0;
  const Eigen::Vector3d d2 = q1 - q0;
  const Eigen::Vector3d r = p0 - q0;
  const double a = d1.squaredNorm();
  const double e = d2.squaredNorm();
  const double f = d2.dot(r);
  if (a <= kEpsilon && e <= kEpsilon) return {0.0, 0.0};
  if (a <= kEpsilon) return {0.0, std::clamp(f / e, 0.0, 1.0)};
  const double c = d1.dot(r);
  if (e <= kEpsilon) return {std::clamp(-c / a, 0.0, 1.0), 0.0};
  const double b = d1.dot(d2);
  const double denom = a * e - b * b;  // >= 0; 0 when parallel
  double s = denom > kEpsilon * a * e ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
  double t = (b * s + f) / e;
  if (t < 0.0) {
    t = 0.0;
    s = std::clamp(-c / a, 0.0, 1.0);
  } else if (t > 1.0) {
    t = 1.0;
    s = std::clamp((b - c) / a, 0.0, 1.0);
  }
  return {s, t};
}

ShapeDistance Distance(const Capsule& a, const Capsule& b) {
  const SegmentParameters st = ClosestSegmentParameters(a.a, a.b, b.a, b.b);
  const Eigen::Vector3d pa = a.a + st.s * (a.b - a.a);
  const Eigen::Vector3d pb = b.a + st.t * (b.b - b.a);
  const Eigen::Vector3d delta = pb - pa;
  const double centre_distance = delta.norm();
  // Intersecting segments: any direction separates the radii.
  const Eigen::Vector3d n = centre_distance > 0.0 ? Eigen::Vector3d(delta / centre_distance)
                                                  : AnyPerpendicular(a.b - a.a);
  // Penetrating too: pa + r_a n is a's deepest point in b and pb - r_b n where it leaves b.
  return {centre_distance - a.radius - b.radius, pa + a.radius * n, pb - b.radius * n};
}

ShapeDistance Distance(const Capsule& a, const Box& b) {
  const Eigen::Matrix3d rt = b.rotation.transpose();
  const Eigen::Vector3d p0 = rt * (a.a - b.centre);
  const Eigen::Vector3d d = rt * (a.b - a.a);
  const SegmentBoxResult r = SegmentBox(p0, d, b.half_extents);
  const Eigen::Vector3d p = p0 + r.t * d;  // box frame
  Eigen::Vector3d on_box;
  Eigen::Vector3d normal;  // from the box towards the segment point, box frame
  if (r.distance > 0.0) {
    on_box = p.cwiseMax(-b.half_extents).cwiseMin(b.half_extents);
    normal = (p - on_box) / r.distance;
  } else {
    std::tie(on_box, normal) = NearestFace(p, b.half_extents);
  }
  const Eigen::Vector3d world_normal = b.rotation * normal;
  const Eigen::Vector3d point_a = a.a + r.t * (a.b - a.a) - a.radius * world_normal;
  const double distance = r.distance - a.radius;
  if (distance >= 0.0 || r.distance > 0.0) {
    // Separated, or only the radius reaches into the box: the closest surface points.
    return {distance, point_a, b.centre + b.rotation * on_box};
  }
  return {distance, point_a, point_a + (-distance) * world_normal};
}

ShapeDistance Distance(const Box& a, const Box& b) {
  ShapeDistance separated;
  if (SeparatedBoxDistance(a, b, separated)) return separated;
  return BoxDistanceByEdges(a, b);
}

ShapeDistance BoxDistanceByEdges(const Box& a, const Box& b) {
  const ShapeDistance ab = EdgesAgainstBox(a, b);
  const ShapeDistance ba = EdgesAgainstBox(b, a);
  return ab.distance <= ba.distance ? ab : Swapped(ba);
}

ShapeDistance Distance(const Capsule& a, const HalfSpace& b) {
  const double da = b.normal.dot(a.a) - b.offset;
  const double db = b.normal.dot(a.b) - b.offset;
  const Eigen::Vector3d centre = da <= db ? a.a : a.b;
  const double distance = std::min(da, db) - a.radius;
  const Eigen::Vector3d point_a = centre - a.radius * b.normal;
  return {distance, point_a, point_a - distance * b.normal};
}

ShapeDistance Distance(const Box& a, const HalfSpace& b) {
  ShapeDistance best{kInf, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  for (const Eigen::Vector3d& corner : Corners(a)) {
    const double d = b.normal.dot(corner) - b.offset;
    if (d < best.distance) best = {d, corner, corner - d * b.normal};
  }
  return best;
}

CollisionModel::CollisionModel(const std::filesystem::path& urdf_path,
                               const std::filesystem::path& geometry_path) {
  urdf::ModelInterfaceSharedPtr model;
  try {
    model = urdf::parseURDFFile(urdf_path.string());
  } catch (const std::exception& e) {
    Fail(urdf_path, std::string("not a valid URDF: ") + e.what());
  }
  if (!model || !model->getRoot()) {
    Fail(urdf_path, "missing, unreadable or not a valid URDF (urdfdom's reason is on stderr)");
  }
  urdf::LinkConstSharedPtr link = model->getRoot();
  link_names_.push_back(link->name);
  while (link->name != kRacketLink) {
    if (link->child_joints.size() != 1) {
      Fail(urdf_path, "link '" + link->name + "' has " + std::to_string(link->child_joints.size()) +
                          " child joints: expected a single chain to '" + kRacketLink + "'");
    }
    const urdf::Joint& joint = *link->child_joints.front();
    const urdf::LinkConstSharedPtr child = model->getLink(joint.child_link_name);
    if (!child) Fail(urdf_path, "joint '" + joint.name + "' has no child link");
    Joint j;
    j.origin = ToIsometry(joint.parent_to_joint_origin_transform);
    const Eigen::Vector3d axis(joint.axis.x, joint.axis.y, joint.axis.z);
    switch (joint.type) {
      case urdf::Joint::FIXED:
        j.type = Joint::Type::kFixed;
        break;
      case urdf::Joint::REVOLUTE:
      case urdf::Joint::PRISMATIC:
        if (axis.norm() == 0.0) Fail(urdf_path, "joint '" + joint.name + "' has a zero axis");
        j.type =
            joint.type == urdf::Joint::REVOLUTE ? Joint::Type::kRevolute : Joint::Type::kPrismatic;
        j.axis = axis.normalized();
        j.q_index = joint_count_++;
        break;
      default:
        Fail(urdf_path, "joint '" + joint.name + "' is not fixed, revolute or prismatic");
    }
    joints_.push_back(j);
    link_names_.push_back(child->name);
    link = child;
  }
  link_poses_.assign(link_names_.size(), Eigen::Isometry3d::Identity());

  const core::ConfigDocument doc = core::ConfigDocument::FromFile(geometry_path);
  const core::ConfigNode root = doc.Root();
  const core::ConfigNode section = root.Child("collision");
  const auto skip = static_cast<std::size_t>(section.Integer("self_collision_skip", 0, 100));
  const core::ConfigNode robot = section.Child("robot");
  for (const std::string& link_name : robot.Keys()) {
    const auto it = std::find(link_names_.begin(), link_names_.end(), link_name);
    if (it == link_names_.end()) {
      Fail(geometry_path,
           robot.path() + "." + link_name + ": no link of that name in " + urdf_path.string());
    }
    const core::ConfigNode shapes = robot.Child(link_name);
    body_names_.push_back(link_name);
    for (const std::string& shape_name : shapes.Keys()) {
      PlacedShape placed;
      placed.body = body_names_.size() - 1;
      placed.link = static_cast<std::size_t>(it - link_names_.begin());
      placed.on_robot = true;
      placed.local = ParseShape(shapes, shape_name);
      shapes_.push_back(placed);
    }
    shapes.ExpectNoOtherKeys();
  }
  robot.ExpectNoOtherKeys();
  const core::ConfigNode environment = section.Child("environment");
  for (const char* name : {"table", "net"}) {
    body_names_.emplace_back(name);
    PlacedShape placed;
    placed.body = body_names_.size() - 1;
    placed.local = ParseShape(environment, name);
    shapes_.push_back(placed);
  }
  {
    body_names_.emplace_back("floor");
    PlacedShape placed;
    placed.body = body_names_.size() - 1;
    placed.local.name = "floor";
    placed.local.kind = CollisionShape::Kind::kHalfSpace;
    placed.local.half_space = {
        Eigen::Vector3d::UnitZ(),
        environment.Number("floor_z", core::NumberRange::Closed(-100.0, 100.0), "m")};
    shapes_.push_back(placed);
  }
  environment.ExpectNoOtherKeys();
  section.ExpectNoOtherKeys();
  root.ExpectNoOtherKeys();

  for (std::size_t i = 0; i < shapes_.size(); ++i) {
    shapes_[i].world = shapes_[i].local;
    if (!shapes_[i].on_robot) continue;
    for (std::size_t k = 0; k < shapes_.size(); ++k) {
      if (k == i) continue;
      const PlacedShape& other = shapes_[k];
      if (other.on_robot) {
        const std::size_t apart = shapes_[i].link > other.link ? shapes_[i].link - other.link
                                                               : other.link - shapes_[i].link;
        // Each robot pair once (k > i), and only links far enough apart in the chain.
        if (k < i || apart <= skip) continue;
      }
      // The shape that moves relative to the other, and from which chain joint on: for a self
      // pair the farther one, by the joints after the nearer one's link; for an environment pair
      // the robot shape, by every joint.
      const bool self = shapes_[k].on_robot;
      Pair pair{i, k, i, 0};
      if (self) {
        pair.moved = shapes_[k].link > shapes_[i].link ? k : i;
        pair.first_joint = std::min(shapes_[i].link, shapes_[k].link);
      }
      pairs_.push_back(pair);
    }
  }
}

void CollisionModel::LinkPoses(const JointVector& q, std::vector<Eigen::Isometry3d>& out) const {
  if (static_cast<std::size_t>(q.size()) != joint_count_) {
    throw std::invalid_argument("CollisionModel: joint vector of size " + std::to_string(q.size()) +
                                ", expected " + std::to_string(joint_count_));
  }
  if (out.size() != link_names_.size()) out.resize(link_names_.size());
  out[0] = Eigen::Isometry3d::Identity();
  for (std::size_t i = 0; i < joints_.size(); ++i) {
    const Joint& j = joints_[i];
    Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
    if (j.type == Joint::Type::kRevolute) {
      motion.linear() = Eigen::AngleAxisd(q[j.q_index], j.axis).toRotationMatrix();
    } else if (j.type == Joint::Type::kPrismatic) {
      motion.translation() = q[j.q_index] * j.axis;
    }
    out[i + 1] = out[i] * j.origin * motion;
  }
}

double CollisionModel::Reach(std::size_t i, const PlacedShape& shape, std::span<const double> lower,
                             std::span<const double> upper) const {
  // The largest distance(T p) over the shape's points, for a rigid transform T and a convex
  // distance (to a point or a line): attained at a capsule's end (plus its radius) or a corner.
  const auto farthest = [&](const Eigen::Isometry3d& t, const auto& squared) {
    return Farthest(shape.local, [&](const Eigen::Vector3d& p) { return squared(t * p); });
  };
  // Joint i's child frame, whose axis passes through its origin, to the next movable joint's
  // child frame (or the shape's link): fixed joints only, so exactly known.
  const Eigen::Vector3d axis = joints_[i].axis;
  const auto from_axis = [&](const Eigen::Vector3d& p) {
    return (p - p.dot(axis) * axis).squaredNorm();
  };
  const auto from_origin = [](const Eigen::Vector3d& p) { return p.squaredNorm(); };
  Eigen::Isometry3d chain = Eigen::Isometry3d::Identity();
  std::size_t m = i + 1;
  for (; m < shape.link && joints_[m].type == Joint::Type::kFixed; ++m)
    chain = chain * joints_[m].origin;
  if (m == shape.link) return farthest(chain, from_axis);  // rigid in joint i's frame: exact
  // Otherwise by the triangle inequality over the movable joints between: from the axis to the
  // next movable joint's origin, each such joint's offset to the next (exact through the fixed
  // joints between; a prismatic one at its largest extension), and the farthest point of the
  // shape from the last one's origin (exact: rotations about that origin keep distances).
  double reach = std::sqrt(from_axis(chain * joints_[m].origin.translation()));
  for (;;) {
    const Joint& movable = joints_[m];
    if (movable.type == Joint::Type::kPrismatic) {
      reach += std::max(std::abs(lower[movable.q_index]), std::abs(upper[movable.q_index]));
    }
    chain = Eigen::Isometry3d::Identity();  // from this movable joint's child frame on
    std::size_t next = m + 1;
    for (; next < shape.link && joints_[next].type == Joint::Type::kFixed; ++next) {
      chain = chain * joints_[next].origin;
    }
    if (next == shape.link) return reach + farthest(chain, from_origin);
    reach += (chain * joints_[next].origin.translation()).norm();
    m = next;
  }
}

std::vector<double> CollisionModel::PairLeverArms(std::span<const double> lower,
                                                  std::span<const double> upper) const {
  if (lower.size() != joint_count_ || upper.size() != joint_count_) {
    throw std::invalid_argument("CollisionModel::PairLeverArms: one range per joint expected");
  }
  std::vector<double> arms(pairs_.size() * joint_count_, 0.0);
  for (std::size_t p = 0; p < pairs_.size(); ++p) {
    const PlacedShape& moved = shapes_[pairs_[p].moved];
    for (std::size_t i = pairs_[p].first_joint; i < moved.link; ++i) {
      const Joint& j = joints_[i];
      if (j.type == Joint::Type::kFixed) continue;
      arms[p * joint_count_ + j.q_index] =
          j.type == Joint::Type::kPrismatic ? 1.0 : Reach(i, moved, lower, upper);
    }
  }
  return arms;
}

void CollisionModel::PairLeverArmsAtLastQuery(std::size_t pair, std::span<double> out) const {
  if (pair >= pairs_.size() || out.size() != joint_count_) {
    throw std::invalid_argument(
        "CollisionModel::PairLeverArmsAtLastQuery: a pair index and one value per joint expected");
  }
  std::fill(out.begin(), out.end(), 0.0);
  const PlacedShape& moved = shapes_[pairs_[pair].moved];
  for (std::size_t i = pairs_[pair].first_joint; i < moved.link; ++i) {
    const Joint& j = joints_[i];
    if (j.type == Joint::Type::kFixed) continue;
    if (j.type == Joint::Type::kPrismatic) {
      out[j.q_index] = 1.0;
      continue;
    }
    // The joint's axis in the world: through the origin of its child frame (link i + 1), along
    // its axis there; the shape as the last query posed it.
    const Eigen::Isometry3d& frame = link_poses_[i + 1];
    const Eigen::Vector3d axis = frame.linear() * j.axis;
    const Eigen::Vector3d origin = frame.translation();
    out[j.q_index] = Farthest(moved.world, [&](const Eigen::Vector3d& p) {
      const Eigen::Vector3d r = p - origin;
      return (r - r.dot(axis) * axis).squaredNorm();
    });
  }
}

void CollisionModel::PairDistances(const JointVector& q, std::span<double> out) const {
  if (out.size() != pairs_.size()) {
    throw std::invalid_argument("CollisionModel::PairDistances: one value per pair expected");
  }
  PoseShapes(q);
  for (std::size_t p = 0; p < pairs_.size(); ++p)
    out[p] = PairDistance(pairs_[p]).distance;
}

void CollisionModel::PairDistances(const JointVector& q, std::span<const std::uint8_t> evaluate,
                                   std::span<double> out) const {
  if (out.size() != pairs_.size() || evaluate.size() != pairs_.size()) {
    throw std::invalid_argument("CollisionModel::PairDistances: one value per pair expected");
  }
  PoseShapes(q);
  for (std::size_t p = 0; p < pairs_.size(); ++p) {
    if (evaluate[p] != 0) out[p] = PairDistance(pairs_[p]).distance;
  }
}

void CollisionModel::PosedShapes(const JointVector& q, std::vector<PosedShape>& out) const {
  PoseShapes(q);
  out.clear();
  for (const PlacedShape& shape : shapes_)
    out.push_back({body_names_[shape.body], shape.on_robot ? &shape.world : &shape.local});
}

void CollisionModel::PoseShapes(const JointVector& q) const {
  LinkPoses(q, link_poses_);
  for (PlacedShape& shape : shapes_) {
    if (shape.on_robot) PoseInto(shape.local, link_poses_[shape.link], shape.world);
  }
}

ShapeDistance CollisionModel::PairDistance(const Pair& pair) const {
  const CollisionShape& a = shapes_[pair.a].world;
  const CollisionShape& b = shapes_[pair.b].world;
  using Kind = CollisionShape::Kind;
  if (a.kind == Kind::kCapsule) {
    switch (b.kind) {
      case Kind::kCapsule:
        return Distance(a.capsule, b.capsule);
      case Kind::kBox:
        return Distance(a.capsule, b.box);
      case Kind::kHalfSpace:
        return Distance(a.capsule, b.half_space);
    }
  }
  // Robot shapes are capsules or boxes.
  switch (b.kind) {
    case Kind::kCapsule:
      return Swapped(Distance(b.capsule, a.box));
    case Kind::kBox:
      return Distance(a.box, b.box);
    case Kind::kHalfSpace:
      return Distance(a.box, b.half_space);
  }
  return {kInf, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
}

CollisionDistance CollisionModel::MinimumDistance(const JointVector& q) const {
  PoseShapes(q);
  CollisionDistance best;
  best.distance = kInf;
  for (const Pair& pair : pairs_) {
    const ShapeDistance d = PairDistance(pair);
    if (d.distance < best.distance) {
      best.distance = d.distance;
      best.body_a = body_names_[shapes_[pair.a].body];
      best.shape_a = shapes_[pair.a].local.name;
      best.body_b = body_names_[shapes_[pair.b].body];
      best.shape_b = shapes_[pair.b].local.name;
      best.point_a = d.point_a;
      best.point_b = d.point_b;
    }
  }
  return best;
}

bool CollisionModel::InCollision(const JointVector& q, double margin) const {
  PoseShapes(q);
  for (const Pair& pair : pairs_) {
    if (PairDistance(pair).distance <= margin) return true;
  }
  return false;
}

}  // namespace ace::robot
