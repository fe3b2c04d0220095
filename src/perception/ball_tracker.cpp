// The ball tracker's EKF: prediction through the physics module's flight and contacts, its
// Jacobian by forward differences of the same prediction, updates in Joseph form.
#include "ace/perception/ball_tracker.hpp"

#include <cmath>

#include <Eigen/Cholesky>

namespace ace::perception {
namespace {

using Matrix6 = Eigen::Matrix<double, 6, 6>;

// Forward-difference steps: large against the contact times' tolerance (1e-10 s, which moves a
// bounced state by about 5e-10 m) and small against the flight's curvature.
constexpr double kPositionStep = 1e-5;  // [m]
constexpr double kVelocityStep = 1e-4;  // [m/s]

}  // namespace

const char* ToString(TrackStatus status) {
  switch (status) {
    case TrackStatus::kNone:
      return "none";
    case TrackStatus::kTracking:
      return "tracking";
    case TrackStatus::kLost:
      return "lost";
  }
  return "unknown";
}

const char* ToString(TrackUpdate update) {
  switch (update) {
    case TrackUpdate::kStarted:
      return "started";
    case TrackUpdate::kUpdated:
      return "updated";
    case TrackUpdate::kGated:
      return "gated";
    case TrackUpdate::kRestarted:
      return "restarted";
    case TrackUpdate::kStale:
      return "stale";
    case TrackUpdate::kEnded:
      return "ended";
  }
  return "unknown";
}

BallTracker::BallTracker(const physics::PhysicsParams& physics, const BallTrackerSettings& settings)
    : predictor_(physics), settings_(settings) {
  events_.reserve(16);
}

void BallTracker::Start(double t, const Eigen::Vector3d& p, const Eigen::Matrix3d& r) {
  tracking_ = true;
  state_.t = t;
  state_.p = p;
  state_.v.setZero();
  state_.covariance.setZero();
  state_.covariance.topLeftCorner<3, 3>() = r;
  state_.covariance.bottomRightCorner<3, 3>().diagonal().setConstant(
      settings_.initial_velocity_std * settings_.initial_velocity_std);
  last_measurement_t_ = t;
  refused_in_a_row_ = 0;
  track_length_ = 1;
}

physics::BallState BallTracker::Lifted(const Eigen::Vector3d& p, const Eigen::Vector3d& v) const {
  physics::BallState s{p, v, spin_};
  // A filtered centre a little inside the table (noise at a bounce) is lifted onto its surface:
  // the predictor only finds contacts whose gap closes during a step.
  const physics::TableParams& table = predictor_.params().table;
  const double r = predictor_.params().ball.radius;
  if (std::abs(s.p.x()) <= table.length / 2 && std::abs(s.p.y()) <= table.width / 2 &&
      s.p.z() < r && s.p.z() > r - table.thickness) {
    s.p.z() = r;
  }
  return s;
}

bool BallTracker::Propagate(const TrackedBall& from, double t, TrackedBall& to) const {
  const double dt = t - from.t;
  if (!(dt > 0.0)) {
    to = from;
    return true;
  }
  const auto advance = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& v,
                           std::vector<physics::ContactEvent>* events, physics::BallState& out) {
    out = Lifted(p, v);
    double time = from.t;
    return predictor_.Advance(out, time, t, events) == physics::TrajectoryEnd::kTimeLimit;
  };
  events_.clear();
  physics::BallState nominal;
  if (!advance(from.p, from.v, &events_, nominal)) return false;
  // F = d(p, v)(t) / d(p, v)(t0), a column per perturbed coordinate.
  Matrix6 f;
  for (int i = 0; i < 6; ++i) {
    Eigen::Vector3d p = from.p;
    Eigen::Vector3d v = from.v;
    const double step = i < 3 ? kPositionStep : kVelocityStep;
    (i < 3 ? p : v)(i % 3) += step;
    physics::BallState perturbed;
    if (advance(p, v, nullptr, perturbed)) {
      f.col(i).head<3>() = (perturbed.p - nominal.p) / step;
      f.col(i).tail<3>() = (perturbed.v - nominal.v) / step;
    } else {
      // (the perturbed flight ended, e.g. on the net's cord: ballistic coupling instead)
      f.col(i).setZero();
      f(i, i) = 1.0;
      if (i >= 3) f(i - 3, i) = dt;
    }
  }
  // Continuous white-noise acceleration per axis, and the bounces' velocity noise.
  const double q = settings_.acceleration_noise;
  Matrix6 noise = Matrix6::Zero();
  for (int a = 0; a < 3; ++a) {
    noise(a, a) = q * dt * dt * dt / 3.0;
    noise(a, a + 3) = noise(a + 3, a) = q * dt * dt / 2.0;
    noise(a + 3, a + 3) = q * dt;
  }
  for (const physics::ContactEvent& e : events_) {
    if (e.surface == physics::ContactSurface::kTable) {
      noise.bottomRightCorner<3, 3>().diagonal().array() +=
          settings_.bounce_velocity_noise * settings_.bounce_velocity_noise;
    }
  }
  to.covariance = f * from.covariance * f.transpose() + noise;
  to.covariance = (0.5 * (to.covariance + to.covariance.transpose())).eval();  // (aliasing)
  to.p = nominal.p;
  to.v = nominal.v;
  to.t = t;
  return true;
}

TrackUpdate BallTracker::Update(double t, const Eigen::Vector3d& p,
                                const Eigen::Matrix3d& covariance) {
  const Eigen::Matrix3d r = covariance + Eigen::Matrix3d::Identity() * settings_.measurement_floor *
                                             settings_.measurement_floor;
  const auto count = [&](TrackUpdate u) {
    ++counts_[static_cast<int>(u)];
    return u;
  };
  if (!tracking_ || t - last_measurement_t_ > settings_.lost_after) {
    Start(t, p, r);
    return count(TrackUpdate::kStarted);
  }
  if (t < state_.t) return count(TrackUpdate::kStale);
  if (!Propagate(state_, t, state_)) {
    Start(t, p, r);
    return count(TrackUpdate::kEnded);
  }
  const Eigen::Vector3d innovation = p - state_.p;
  const Eigen::Matrix3d s = state_.covariance.topLeftCorner<3, 3>() + r;
  const Eigen::LLT<Eigen::Matrix3d> llt(s);
  const double distance2 = innovation.dot(llt.solve(innovation));
  if (llt.info() != Eigen::Success || !(distance2 <= settings_.gate)) {
    if (++refused_in_a_row_ >= settings_.restart_after) {
      Start(t, p, r);
      return count(TrackUpdate::kRestarted);
    }
    return count(TrackUpdate::kGated);
  }
  // K = P H' S^-1 with H = [I 0]; Joseph form keeps P symmetric and positive.
  const Eigen::Matrix<double, 6, 3> k =
      llt.solve(state_.covariance.leftCols<3>().transpose()).transpose();
  Matrix6 i_kh = Matrix6::Identity();
  i_kh.leftCols<3>() -= k;
  const Eigen::Matrix<double, 6, 1> correction = k * innovation;
  state_.p += correction.head<3>();
  state_.v += correction.tail<3>();
  state_.covariance = i_kh * state_.covariance * i_kh.transpose() + k * r * k.transpose();
  last_measurement_t_ = t;
  refused_in_a_row_ = 0;
  ++track_length_;
  return count(TrackUpdate::kUpdated);
}

bool BallTracker::PredictTo(double t) {
  if (!tracking_ || t < state_.t) return false;
  TrackedBall next;
  if (!Propagate(state_, t, next)) return false;
  state_ = next;
  return true;
}

bool BallTracker::StateAt(double t, TrackedBall& out) const {
  if (!tracking_ || t < state_.t) return false;
  return Propagate(state_, t, out);
}

void BallTracker::PredictTrajectory(double t_end, double sample_dt,
                                    physics::Trajectory& out) const {
  out.Clear();
  if (!tracking_) return;
  predictor_.Predict(Lifted(state_.p, state_.v), state_.t, t_end, sample_dt, out);
}

TrackStatus BallTracker::Status(double now) const {
  if (!tracking_) return TrackStatus::kNone;
  return now - last_measurement_t_ > settings_.lost_after ? TrackStatus::kLost
                                                          : TrackStatus::kTracking;
}

TrackSnapshot BallTracker::Snapshot() const {
  return {tracking_, state_, last_measurement_t_, spin_, track_length_};
}

void BallTracker::Restore(const TrackSnapshot& snapshot) {
  tracking_ = snapshot.tracking;
  state_ = snapshot.state;
  last_measurement_t_ = snapshot.last_measurement_t;
  spin_ = snapshot.spin;
  track_length_ = snapshot.track_length;
  refused_in_a_row_ = 0;
}

}  // namespace ace::perception
