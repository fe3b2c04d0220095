#include "ace/spin/cmax.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include <Eigen/Eigenvalues>

namespace ace::spin {
namespace {

// A vote's weights along one axis at x (cell centres at integers): the quadratic B-spline over
// three cells, so that the objective has a continuous gradient (bilinear votes put a kink in it
// wherever an event crosses a cell's edge, and the line search stalled on them).
struct SplineWeights {
  int first;  // the first of the three cells, in padded coordinates
  double w[3];
  double dw[3];  // d(w)/dx
};

SplineWeights Spline(double x, int cells) {
  SplineWeights s;
  // x is in [-0.5, cells - 0.5] on a face, so truncation is the floor here (std::floor is a call
  // without SSE4.1) and only the far edge needs a bound.
  const int i = std::min(static_cast<int>(x + 0.5), cells - 1);
  const double f = x - i;
  s.first = i;  // cell i - 1, padded
  s.w[0] = 0.5 * (0.5 - f) * (0.5 - f);
  s.w[1] = 0.75 - f * f;
  s.w[2] = 0.5 * (0.5 + f) * (0.5 + f);
  s.dw[0] = f - 0.5;
  s.dw[1] = -2.0 * f;
  s.dw[2] = 0.5 + f;
  return s;
}

// The cube face a point projects onto: its major axis, and the two axes of the face's image.
struct Face {
  int axis, b, c;
};

Face FaceOf(const Eigen::Vector3d& abs_r) {
  const int axis =
      abs_r.x() >= abs_r.y() ? (abs_r.x() >= abs_r.z() ? 0 : 2) : (abs_r.y() >= abs_r.z() ? 1 : 2);
  return {axis, axis == 2 ? 0 : axis + 1, axis == 0 ? 2 : axis - 1};
}

// The image of warped events on the ball's surface: a cube map, each face padded with a ring of
// cells that catch the votes falling off its edge (they are dropped: that only happens within
// a cell of an edge). One per estimate, reused by its stages and evaluations.
class WarpedEventImage {
 public:
  // Sized for maps of up to `max_cells` per face and `max_events` events.
  WarpedEventImage(int max_cells, std::size_t max_events) {
    const std::size_t stride = static_cast<std::size_t>(max_cells) + 2;
    image_.resize(6 * stride * stride);
    votes_.resize(max_events);
  }

  void SetCells(int cells) {
    cells_ = cells;
    stride_ = static_cast<std::size_t>(cells) + 2;
    face_ = stride_ * stride_;
  }

  // The image's sum of squares over the event count; its gradient with respect to w if
  // `gradient` is not null. Two passes over the events when the gradient is asked for: the votes
  // (keeping each event's cell, position and the position's derivatives), then the image read
  // back at each event's cells (d(energy)/d(cell) = 2 cell / n).
  double Energy(const CmaxPoints& points, const Eigen::Vector3d& w, Eigen::Vector3d* gradient) {
    const std::size_t n = points.surface.size();
    if (gradient) gradient->setZero();
    if (n == 0) return 0.0;
    // A non-finite w would give non-finite cells, and a cast of NaN to an index is undefined.
    const double omega = w.norm();
    if (!std::isfinite(omega)) {
      if (gradient) gradient->setConstant(std::numeric_limits<double>::quiet_NaN());
      return std::numeric_limits<double>::quiet_NaN();
    }
    if (gradient && votes_.size() < n) votes_.resize(n);
    double* image = image_.data();
    std::fill(image, image + 6 * face_, 0.0);
    const Eigen::Vector3d u = omega > 0.0 ? Eigen::Vector3d(w / omega) : Eigen::Vector3d::UnitX();
    const double half_cells = 0.5 * cells_;
    for (std::size_t k = 0; k < n; ++k) {
      const Eigen::Vector3d& s = points.surface[k];
      const double dt = points.dt[k];
      // Rodrigues: r = exp(alpha [u]x) s with alpha = -|w| dt.
      const double alpha = -omega * dt;
      const double sin_a = std::sin(alpha);
      const double cos_a = std::cos(alpha);
      const Eigen::Vector3d r = s * cos_a + u.cross(s) * sin_a + u * (u.dot(s) * (1.0 - cos_a));
      const Eigen::Vector3d abs_r = r.cwiseAbs();
      const Face face = FaceOf(abs_r);
      const int axis = face.axis, b = face.b, c = face.c;
      const double inverse_major = 1.0 / abs_r[axis];
      const double x = (r[b] * inverse_major + 1.0) * half_cells - 0.5;
      const double y = (r[c] * inverse_major + 1.0) * half_cells - 0.5;
      const SplineWeights sx = Spline(x, cells_);
      const SplineWeights sy = Spline(y, cells_);
      const std::size_t plane = static_cast<std::size_t>(2 * axis + (r[axis] < 0.0));
      const std::size_t index = plane * face_ + static_cast<std::size_t>(sy.first) * stride_ +
                                static_cast<std::size_t>(sx.first);
      for (std::size_t j = 0; j < 3; ++j) {
        double* row = image + index + j * stride_;
        for (std::size_t i = 0; i < 3; ++i)
          row[i] += sx.w[i] * sy.w[j];
      }
      if (!gradient) continue;

      // r(w + dw) = r + dt [r]x J_l(phi) dw with phi = alpha u = -dt w and SO(3)'s left Jacobian
      // J_l = I + p [phi]x + q [phi]x^2, p = (1 - cos)/alpha^2, q = (alpha - sin)/alpha^3. So an
      // event with v = dE/dr contributes dt J_l' (v x r) to dE/dw, and with phi along u that is
      // dt [S m + C (m x u) + (1 - S) u (u . m)] for m = v x r, S = sin(alpha)/alpha and
      // C = (1 - cos(alpha))/alpha: three sums over the events in the second pass, crossed with
      // or projected on u once.
      double sinc, cosc;  // sin(alpha)/alpha, (1 - cos(alpha))/alpha
      if (std::abs(alpha) < 1e-4) {
        sinc = 1.0 - alpha * alpha / 6.0;
        cosc = 0.5 * alpha;
      } else {
        const double inverse_alpha = 1.0 / alpha;
        sinc = sin_a * inverse_alpha;
        cosc = (1.0 - cos_a) * inverse_alpha;
      }
      votes_[k] = Vote{index, x, y, r, {dt * sinc, dt * cosc, dt * (1.0 - sinc)}};
    }
    ClearRings();

    // The rings are zero. Eigen's reduction keeps several partial sums (a plain loop is one long
    // chain of dependent additions: 20 us for the 15 000 cells).
    const double sum = Eigen::Map<const Eigen::ArrayXd>(image, static_cast<Eigen::Index>(6 * face_))
                           .square()
                           .sum();
    const double scale = 1.0 / static_cast<double>(n);
    if (!gradient) return sum * scale;

    Eigen::Vector3d sums[3] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                               Eigen::Vector3d::Zero()};
    for (std::size_t k = 0; k < n; ++k) {
      const Vote& v = votes_[k];
      const SplineWeights sx = Spline(v.x, cells_);
      const SplineWeights sy = Spline(v.y, cells_);
      double gx = 0.0, gy = 0.0;  // d(energy)/d(x, y), up to 2/n
      for (std::size_t j = 0; j < 3; ++j) {
        const double* row = image + v.index + j * stride_;
        for (std::size_t i = 0; i < 3; ++i) {
          gx += row[i] * sx.dw[i] * sy.w[j];
          gy += row[i] * sx.w[i] * sy.dw[j];
        }
      }
      // d(energy)/dr: x = (r_b / |r_a| + 1) h - 1/2 on the face of axis a, so dx/dr_b = h / |r_a|
      // and dx/dr_a = -h r_b / (|r_a| r_a) (and y with r_c).
      const Face face = FaceOf(v.r.cwiseAbs());
      const double h_over_major = half_cells / std::abs(v.r[face.axis]);
      Eigen::Vector3d de_dr;
      de_dr[face.b] = h_over_major * gx;
      de_dr[face.c] = h_over_major * gy;
      de_dr[face.axis] = -h_over_major * (gx * v.r[face.b] + gy * v.r[face.c]) / v.r[face.axis];
      const Eigen::Vector3d cross = de_dr.cross(v.r);
      for (int m = 0; m < 3; ++m)
        sums[m] += v.coefficient[m] * cross;
    }
    const Eigen::Vector3d g = sums[0] + sums[1].cross(u) + u * u.dot(sums[2]);
    *gradient = 2.0 * scale * g;
    return sum * scale;
  }

 private:
  struct Vote {
    std::size_t index;      // the first of its nine cells
    double x, y;            // on its face, in cells
    Eigen::Vector3d r;      // the rotated point (its face follows from it)
    double coefficient[3];  // dt sin(a)/a, dt (1 - cos(a))/a, dt (1 - sin(a)/a)
  };

  void ClearRings() {
    for (std::size_t f = 0; f < 6; ++f) {
      double* p = image_.data() + f * face_;
      for (std::size_t i = 0; i < stride_; ++i) {
        p[i] = 0.0;
        p[(stride_ - 1) * stride_ + i] = 0.0;
        p[i * stride_] = 0.0;
        p[i * stride_ + stride_ - 1] = 0.0;
      }
    }
  }

  int cells_ = 2;
  std::size_t stride_ = 4;
  std::size_t face_ = 16;
  std::vector<double> image_;
  std::vector<Vote> votes_;
};

// -log(energy) on one stage's events and map: scale-free, so that tolerances and the curvature
// mean the same for any event count and print.
class NegativeLogEnergy {
 public:
  NegativeLogEnergy(const CmaxPoints& points, int cells, WarpedEventImage& image)
      : points_(points), image_(image) {
    image_.SetCells(cells);
  }

  // False where the image is empty (no event on a face's interior).
  bool Evaluate(const Eigen::Vector3d& w, double& cost, Eigen::Vector3d* gradient) {
    ++evaluations_;
    Eigen::Vector3d g;
    const double energy = image_.Energy(points_, w, gradient ? &g : nullptr);
    if (!(energy > 0.0) || !std::isfinite(energy)) return false;
    cost = -std::log(energy);
    if (gradient) *gradient = -g / energy;
    return true;
  }
  int evaluations() const { return evaluations_; }

 private:
  const CmaxPoints& points_;
  WarpedEventImage& image_;
  int evaluations_ = 0;
};

// The Hessian of f at w by differences of its gradient (forward from g, or central), symmetrised.
bool DifferenceHessian(NegativeLogEnergy& f, const Eigen::Vector3d& w, const Eigen::Vector3d& g,
                       double h, bool central, Eigen::Matrix3d& hessian) {
  for (int j = 0; j < 3; ++j) {
    Eigen::Vector3d plus = w, g_plus, g_minus = g;
    plus[j] += h;
    double cost = 0.0;
    if (!f.Evaluate(plus, cost, &g_plus)) return false;
    if (central) {
      Eigen::Vector3d minus = w;
      minus[j] -= h;
      if (!f.Evaluate(minus, cost, &g_minus)) return false;
    }
    hessian.col(j) = (g_plus - g_minus) / (central ? 2.0 * h : h);
  }
  hessian = 0.5 * (hessian + hessian.transpose()).eval();
  return true;
}

struct NewtonResult {
  int iterations = 0;
  double energy = 0.0;  // exp(-f) at the final w; 0 if f could not be evaluated
  Eigen::Vector3d gradient = Eigen::Vector3d::Zero();  // at the final w
  bool has_hessian = false;
  Eigen::Matrix3d hessian = Eigen::Matrix3d::Zero();    // the last one from differences,
  Eigen::Vector3d hessian_w = Eigen::Vector3d::Zero();  // taken here
};

// Minimises f from w: Newton steps in a trust region, halved until f decreases. The Hessian
// comes from forward differences of the gradient at the start and after a step that had to be
// halved; otherwise BFGS updates it from the change of the gradient. Its eigenvalues are taken
// in absolute value, so a direction of negative curvature is descended, not climbed. Three
// parameters and a cheap gradient: a few steps from a start inside the basin (Ceres'
// quasi-Newton line searches took 20 to 80 evaluations per stage on this piecewise quadratic
// objective). `scale` is the change of w that moves the stage's outermost events by one cell:
// the difference step, the trust region and the tolerance are set in it.
NewtonResult MinimiseNewton(NegativeLogEnergy& f, Eigen::Vector3d& w, double scale,
                            double tolerance, int max_iterations) {
  NewtonResult result;
  double cost = 0.0;
  Eigen::Vector3d g;
  if (!f.Evaluate(w, cost, &g)) return result;
  result.energy = std::exp(-cost);
  result.gradient = g;
  double radius = scale;
  Eigen::Matrix3d hessian;
  bool hessian_current = false;
  while (result.iterations < max_iterations) {
    ++result.iterations;
    if (!hessian_current) {
      if (!DifferenceHessian(f, w, g, 0.1 * scale, false, hessian)) break;
      result.hessian = hessian;
      result.hessian_w = w;
      result.has_hessian = true;
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(hessian);
    const Eigen::Vector3d lambda = eigen.eigenvalues().cwiseAbs().cwiseMax(
        std::max(1e-12, 1e-6 * eigen.eigenvalues().cwiseAbs().maxCoeff()));
    const Eigen::Matrix3d& v = eigen.eigenvectors();
    Eigen::Vector3d step = -v * (v.transpose() * g).cwiseQuotient(lambda);
    const bool at_boundary = step.norm() > radius;
    if (at_boundary) step *= radius / step.norm();
    bool accepted = false;
    bool halved = false;
    double new_cost = 0.0;
    Eigen::Vector3d new_g;
    for (int halving = 0; halving < 6 && !accepted; ++halving) {
      accepted = f.Evaluate(w + step, new_cost, &new_g) && new_cost < cost;
      if (!accepted) {
        step *= 0.5;
        halved = true;
      }
    }
    if (!accepted) break;  // no decrease down to 1/32 of the step: at the minimum
    // The trust region grows when the quadratic model predicted the decrease of a step to its
    // edge well, and shrinks to a step that had to be halved.
    const Eigen::Vector3d curved = v * (lambda.cwiseProduct(v.transpose() * step));
    const double predicted = -(g.dot(step) + 0.5 * step.dot(curved));
    const double ratio = predicted > 0.0 ? (cost - new_cost) / predicted : 0.0;
    if (halved) {
      radius = std::max(step.norm(), 0.25 * scale);
    } else if (at_boundary && ratio > 0.75) {
      radius *= 2.0;
    } else if (ratio < 0.25) {
      radius = std::max(0.5 * radius, 0.25 * scale);
    }
    w += step;
    cost = new_cost;
    result.energy = std::exp(-cost);
    const Eigen::Vector3d y = new_g - g;
    g = new_g;
    result.gradient = g;
    if (step.norm() <= tolerance * scale) break;
    // BFGS keeps the Hessian after a step that did not need halving where the curvature along
    // it is positive; otherwise it is differenced again.
    const Eigen::Vector3d hs = hessian * step;
    hessian_current = !halved && y.dot(step) > 0.0 && step.dot(hs) > 0.0;
    if (hessian_current)
      hessian += y * y.transpose() / y.dot(step) - hs * hs.transpose() / step.dot(hs);
  }
  return result;
}

}  // namespace

const char* ToString(CmaxStatus status) {
  switch (status) {
    case CmaxStatus::kOk:
      return "ok";
    case CmaxStatus::kTooFewEvents:
      return "too_few_events";
    case CmaxStatus::kNoCurvature:
      return "no_curvature";
    case CmaxStatus::kBadStart:
      return "bad_start";
    case CmaxStatus::kNoContrast:
      return "no_contrast";
  }
  return "unknown";
}

CmaxEstimator::CmaxEstimator(CmaxConfig config) : config_(std::move(config)) {
  bool stages_ok = !config_.stages.empty();
  for (const CmaxStage& stage : config_.stages)
    stages_ok = stages_ok && stage.cells >= 2 && stage.rotation > 0.0;
  if (!(config_.ball_radius > 0.0) || !stages_ok || config_.max_events == 0 ||
      config_.min_events == 0 || config_.min_events > config_.max_events ||
      config_.max_iterations < 1 || !(config_.step_tolerance > 0.0) ||
      !(config_.min_contrast_gain >= 0.0) || !(config_.temperature > 0.0)) {
    throw std::invalid_argument(
        "CMax: expected a positive ball radius, at least one stage (each with cells >= 2 and a "
        "positive rotation), positive event bounds with min_events <= max_events, max_iterations "
        ">= 1, a positive step "
        "tolerance, a contrast gain >= 0 and a positive temperature");
  }
}

CmaxPoints CmaxEstimator::Prepare(const CmaxWindow& window, double half_length) const {
  return Sample(window, half_length, config_.max_events, TimeOrdered(window));
}

bool CmaxEstimator::TimeOrdered(const CmaxWindow& window) {
  const std::size_t n = std::min(window.rays.size(), window.times.size());
  for (std::size_t k = 0; k < n; ++k) {
    if (!std::isfinite(window.times[k]) || (k > 0 && window.times[k] < window.times[k - 1]))
      return false;
  }
  return true;
}

std::size_t CmaxEstimator::EventStride(std::size_t events, double window_length,
                                       const Eigen::Vector3d& w) const {
  const double rate = w.norm();
  if (!(window_length > 0.0) || !std::isfinite(rate)) return 1;
  double stride = static_cast<double>(events);
  for (const CmaxStage& stage : config_.stages) {
    const double fraction =
        rate > 0.0 ? std::min(1.0, 2.0 * stage.rotation / rate / window_length) : 1.0;
    const std::size_t wanted =
        stage.max_events == 0 ? config_.max_events : std::min(stage.max_events, config_.max_events);
    stride = std::min(stride,
                      static_cast<double>(events) * fraction / (2.0 * static_cast<double>(wanted)));
  }
  return stride >= 1.0 ? static_cast<std::size_t>(stride) : 1;
}

CmaxPoints CmaxEstimator::Sample(const CmaxWindow& window, double half_length,
                                 std::size_t max_events, bool time_ordered) const {
  CmaxPoints points;
  const bool moving = !window.origins.empty();
  const std::size_t n = std::min({window.rays.size(), window.times.size(),
                                  moving ? window.origins.size() : window.rays.size()});
  const auto in_stage = [&](std::size_t k) {
    return std::abs(window.times[k] - window.t_ref) <= half_length;  // false for NaN
  };
  // The stage's events: a range found by bisection in a time-ordered window (a camera's events
  // come in order; a window of 150 000 events took 1 ms to scan three times), else a scan.
  std::size_t begin = 0, end = n, eligible = 0;
  if (time_ordered) {
    const auto first = window.times.begin();
    const auto n_signed = static_cast<std::ptrdiff_t>(n);
    begin = static_cast<std::size_t>(
        std::partition_point(first, first + n_signed,
                             [&](double t) { return t - window.t_ref < -half_length; }) -
        first);
    end = static_cast<std::size_t>(
        std::partition_point(first + static_cast<std::ptrdiff_t>(begin), first + n_signed,
                             [&](double t) { return t - window.t_ref <= half_length; }) -
        first);
    eligible = end - begin;
  } else {
    for (std::size_t k = 0; k < n; ++k) {
      eligible += in_stage(k);
      points.off_ball += !std::isfinite(window.times[k]);  // an unusable time: never on the ball
    }
  }
  const std::size_t stride = std::max<std::size_t>(1, (eligible + max_events - 1) / max_events);
  const double r = config_.ball_radius;
  points.surface.reserve(eligible / stride + 1);
  points.dt.reserve(eligible / stride + 1);
  std::size_t seen = 0;
  for (std::size_t k = begin; k < end; k += time_ordered ? stride : 1) {
    if (!time_ordered && (!in_stage(k) || seen++ % stride != 0)) continue;
    const double dt = window.times[k] - window.t_ref;
    const Eigen::Vector3d centre = window.ball_centre + window.ball_velocity * dt;
    const Eigen::Vector3d d = window.rays[k].normalized();  // a zero ray stays zero and misses
    if (!d.allFinite() || !centre.allFinite()) {
      ++points.off_ball;
      continue;
    }
    const Eigen::Vector3d& origin = moving ? window.origins[k] : window.camera_centre;
    const Eigen::Vector3d oc = centre - origin;
    const double b = d.dot(oc);
    const double discriminant = b * b - (oc.squaredNorm() - r * r);
    if (discriminant < 0.0 || b <= 0.0 || !oc.allFinite()) {
      ++points.off_ball;
      continue;
    }
    const Eigen::Vector3d hit = origin + d * (b - std::sqrt(discriminant));
    points.surface.push_back((hit - centre).normalized());
    points.dt.push_back(dt);
  }
  return points;
}

namespace {

// Points as Prepare makes them: as many times as surface points, unit vectors, finite times.
bool UsablePoints(const CmaxPoints& points) {
  if (points.dt.size() != points.surface.size()) return false;
  for (std::size_t k = 0; k < points.surface.size(); ++k) {
    if (!std::isfinite(points.dt[k]) || !(std::abs(points.surface[k].norm() - 1.0) < 1e-6))
      return false;
  }
  return true;
}

}  // namespace

double CmaxEstimator::Objective(const CmaxPoints& points, const Eigen::Vector3d& w) const {
  if (!UsablePoints(points)) return std::numeric_limits<double>::quiet_NaN();
  WarpedEventImage image(config_.stages.back().cells, 0);
  image.SetCells(config_.stages.back().cells);
  return image.Energy(points, w, nullptr);
}

Eigen::Vector3d CmaxEstimator::ObjectiveGradient(const CmaxPoints& points,
                                                 const Eigen::Vector3d& w) const {
  if (!UsablePoints(points))
    return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  WarpedEventImage image(config_.stages.back().cells, points.surface.size());
  image.SetCells(config_.stages.back().cells);
  Eigen::Vector3d gradient;
  image.Energy(points, w, &gradient);
  return gradient;
}

CmaxResult CmaxEstimator::Estimate(const CmaxWindow& window,
                                   const Eigen::Vector3d& initial_w) const {
  CmaxResult result;
  result.w = initial_w;
  if (!std::isfinite(initial_w.norm())) {  // also one whose norm overflows
    result.status = CmaxStatus::kBadStart;
    return result;
  }
  const bool time_ordered = TimeOrdered(window);
  const std::size_t n = std::min(window.rays.size(), window.times.size());
  double span = 0.0;  // the window's half-length
  if (time_ordered && n > 0) {
    span = std::max(std::abs(window.times[0] - window.t_ref),
                    std::abs(window.times[n - 1] - window.t_ref));
  } else {
    for (std::size_t k = 0; k < n; ++k)
      if (std::isfinite(window.times[k]))
        span = std::max(span, std::abs(window.times[k] - window.t_ref));
  }

  int max_cells = 2;
  for (const CmaxStage& stage : config_.stages)
    max_cells = std::max(max_cells, stage.cells);
  WarpedEventImage image(max_cells, config_.max_events);

  // Coarse to fine. A wrong spin misplaces an event by the error times its time from t_ref, and
  // a relative error misplaces it by the rotation it has made: the first stage takes the events
  // within a small rotation of t_ref on a coarse map, each later one more, on finer maps, each
  // starting from the previous maximum. Each stage samples its own events from the window.
  Eigen::Vector3d w = initial_w;
  const auto half_length = [&](const CmaxStage& stage) {
    return stage.rotation / std::max(w.norm(), 1e-9);
  };
  // The change of w that moves an event at the stage's edge by one cell (2 / cells of the unit
  // cube's face).
  const auto scale = [&](const CmaxStage& stage) {
    return 2.0 / stage.cells / std::max(std::min(half_length(stage), span), 1e-6);
  };
  const auto events = [&](const CmaxStage& stage) {
    return stage.max_events > 0 ? std::min(stage.max_events, config_.max_events)
                                : config_.max_events;
  };
  NewtonResult newton;
  const auto solve = [&](const CmaxStage& stage, const CmaxPoints& subset) {
    NegativeLogEnergy f(subset, stage.cells, image);
    newton = MinimiseNewton(f, w, scale(stage), config_.step_tolerance, config_.max_iterations);
    result.iterations += newton.iterations;
    result.evaluations += f.evaluations();
  };
  for (std::size_t i = 0; i + 1 < config_.stages.size(); ++i) {
    const CmaxStage& stage = config_.stages[i];
    const CmaxStage& next = config_.stages[i + 1];
    // A stage that takes the whole window on the next one's map adds nothing to it.
    if (half_length(stage) >= span && stage.cells == next.cells) continue;
    const CmaxPoints stage_points = Sample(window, half_length(stage), events(stage), time_ordered);
    if (stage_points.surface.size() < config_.min_events) continue;
    solve(stage, stage_points);
  }
  const CmaxStage& last = config_.stages.back();
  const CmaxPoints points = Sample(window, half_length(last), events(last), time_ordered);
  result.events_used = points.surface.size();
  result.events_off_ball = points.off_ball;
  if (points.surface.size() < config_.min_events) return result;
  solve(last, points);
  result.w = w;
  result.objective = newton.energy;
  image.SetCells(last.cells);
  result.initial_objective = image.Energy(points, initial_w, nullptr);
  result.still_objective = image.Energy(points, Eigen::Vector3d::Zero(), nullptr);
  result.evaluations += 2;
  if (!(result.objective >= config_.min_contrast_gain * result.still_objective)) {
    result.status = CmaxStatus::kNoContrast;
    return result;
  }

  // The curvature of -log(objective) at the maximum, from differences of the gradient: the last
  // stage's Hessian, differenced again here if the stage moved more than a tenth of a cell's
  // worth since (BFGS carried it on). The spline votes make the gradient continuous but not
  // smooth, so if that one is not positive definite (a flat direction whose kinks the small step
  // straddled), central differences with wider steps (the curvature of the peak at a coarser
  // scale) are tried.
  const auto positive_definite = [](const Eigen::Matrix3d& m) {
    return Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(m).eigenvalues().minCoeff() > 0.0;
  };
  NegativeLogEnergy objective(points, last.cells, image);
  Eigen::Matrix3d hessian = newton.hessian;
  bool have = newton.has_hessian;
  if (have && (w - newton.hessian_w).norm() > 0.1 * scale(last))
    have = DifferenceHessian(objective, w, newton.gradient, 0.1 * scale(last), false, hessian);
  bool positive = have && positive_definite(hessian);
  for (const double h : {0.4, 1.6}) {
    if (positive ||
        !DifferenceHessian(objective, w, Eigen::Vector3d::Zero(), h * scale(last), true, hessian))
      break;
    positive = positive_definite(hessian);
  }
  result.evaluations += objective.evaluations();
  if (!positive) {
    result.status = CmaxStatus::kNoCurvature;
    return result;
  }
  // Laplace: the objective's log as a log-likelihood of n events.
  result.covariance =
      config_.temperature * hessian.inverse() / static_cast<double>(points.surface.size());
  result.status = CmaxStatus::kOk;
  return result;
}

}  // namespace ace::spin
