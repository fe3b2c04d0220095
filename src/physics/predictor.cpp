// Fixed-step RK4 integration with contact events located by bisection on the step length.
//
// Each step starts from a state where the gaps (table, net plane, net top, floor) are open, zero
// (touching) or negative (a gap the ball is inside of: the net top while it straddles the plane,
// the table plane beside the table). A gap that is open or zero at the start and closed at the
// end of the step brackets a contact; bisection on tau in (0, h], each trial a
// single RK4 step of length tau from the step start, locates it to
// integration.event_time_tolerance. Bisection is chosen over secant methods: it needs about 24
// halvings for a 1 ms step and never fails, and a contact costs a few microseconds.
#include "ace/physics/predictor.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace ace::physics {

const char* ToString(ContactSurface surface) {
  switch (surface) {
    case ContactSurface::kTable:
      return "table";
    case ContactSurface::kNet:
      return "net";
    case ContactSurface::kFloor:
      return "floor";
    case ContactSurface::kRacket:
      return "racket";
  }
  return "unknown";
}

const char* ToString(TrajectoryEnd end) {
  switch (end) {
    case TrajectoryEnd::kTimeLimit:
      return "time_limit";
    case TrajectoryEnd::kNet:
      return "net";
    case TrajectoryEnd::kFloor:
      return "floor";
    case TrajectoryEnd::kRolling:
      return "rolling";
    case TrajectoryEnd::kContactLimit:
      return "contact_limit";
    case TrajectoryEnd::kDiverged:
      return "diverged";
  }
  return "unknown";
}

namespace {

std::string Format(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", x);
  return text;
}

}  // namespace

BallPredictor::BallPredictor(const PhysicsParams& params) : params_(params), flight_(params) {}

std::optional<std::string> BallPredictor::CheckStart(const BallState& s) const {
  if (!s.p.allFinite() || !s.v.allFinite() || !s.w.allFinite()) {
    return "the ball state is not finite";
  }
  if (s.v.norm() > kMaxBallSpeed) {
    return "speed " + Format(s.v.norm()) + " m/s is over the " + Format(kMaxBallSpeed) +
           " m/s the models are made for";
  }
  if (s.w.norm() > kMaxBallSpin) {
    return "spin " + Format(s.w.norm()) + " rad/s is over the " + Format(kMaxBallSpin) +
           " rad/s the models are made for";
  }
  const double r = params_.ball.radius;
  const TableParams& table = params_.table;
  // The table is modelled by its top surface only: below it, inside its outline, a ball could
  // pass up through the table.
  if (std::abs(s.p.x()) <= table.length / 2 && std::abs(s.p.y()) <= table.width / 2 &&
      s.p.z() < r && s.p.z() > r - table.height) {
    return "the ball is inside or under the table";
  }
  if (Gap(Surface::kNetPlane, s, 1.0) < 0.0 && Gap(Surface::kNetPlane, s, -1.0) < 0.0 &&
      IsContact(Surface::kNetPlane, s)) {
    return "the ball overlaps the net";
  }
  if (s.p.z() < r - table.height) return "the ball is below the floor";
  return std::nullopt;
}

bool BallPredictor::WithinNetSpan(const BallState& s) const {
  return std::abs(s.p.y()) <= params_.table.width / 2 + params_.net.overhang;
}

double BallPredictor::Gap(Surface surface, const BallState& s, double net_side) const {
  const double r = params_.ball.radius;
  switch (surface) {
    case Surface::kTable:
      return s.p.z() - r;
    case Surface::kNetPlane:
      // Signed on the side the step started from, so that a fast ball cannot jump the plane.
      return net_side * s.p.x() - r;
    case Surface::kNetTop:
      return std::hypot(s.p.x(), s.p.z() - params_.net.height) - r;
    case Surface::kFloor:
      return s.p.z() - r + params_.table.height;
  }
  return 1.0;
}

bool BallPredictor::IsContact(Surface surface, const BallState& s) const {
  const double r = params_.ball.radius;
  switch (surface) {
    case Surface::kTable:
      return std::abs(s.p.x()) <= params_.table.length / 2 &&
             std::abs(s.p.y()) <= params_.table.width / 2;
    case Surface::kNetPlane:
      // The net is a vertical strip in x = 0 from the table surface up to net.height, reaching
      // net.overhang beyond each side line.
      return WithinNetSpan(s) && s.p.z() - r < params_.net.height && s.p.z() + r > 0.0;
    case Surface::kNetTop:
      return WithinNetSpan(s);
    case Surface::kFloor:
      return true;
  }
  return false;
}

double BallPredictor::LocateContact(Surface surface, const BallState& s, double h,
                                    double net_side) const {
  double lo = 0.0;  // gap open
  double hi = h;    // gap closed
  while (hi - lo > params_.integration.event_time_tolerance) {
    const double mid = 0.5 * (lo + hi);
    if (Gap(surface, flight_.Step(s, mid), net_side) > 0.0) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return hi;
}

TrajectoryEnd BallPredictor::Advance(BallState& state, double& t, double t_to,
                                     std::vector<ContactEvent>* events) const {
  return AdvanceImpl(state, t, t_to, events, nullptr);
}

TrajectoryEnd BallPredictor::AdvanceToContact(BallState& state, double& t, double t_to,
                                              std::optional<ContactEvent>& contact) const {
  contact.reset();
  return AdvanceImpl(state, t, t_to, nullptr, &contact);
}

TrajectoryEnd BallPredictor::AdvanceImpl(BallState& state, double& t, double t_to,
                                         std::vector<ContactEvent>* events,
                                         std::optional<ContactEvent>* first_contact) const {
  constexpr Surface kSurfaces[] = {Surface::kTable, Surface::kNetPlane, Surface::kNetTop,
                                   Surface::kFloor};
  const double max_step = params_.integration.max_step;
  // Time is integrated as an offset from the start: step lengths keep their precision however
  // large the absolute time.
  const double t_start = t;
  const double span = t_to - t_start;
  double elapsed = 0.0;
  std::size_t contacts = 0;
  while (elapsed < span) {
    const double remaining = span - elapsed;
    // Equal steps no longer than max_step that end exactly on t_to.
    const double steps = std::max(1.0, std::ceil(remaining / max_step * (1.0 - 1e-12)));
    const double h = remaining / steps;
    const double net_side = state.p.x() >= 0.0 ? 1.0 : -1.0;
    const BallState next = flight_.Step(state, h);
    constexpr double kDivergedSpeedSquared = 4.0 * kMaxBallSpeed * kMaxBallSpeed;
    if (!next.p.allFinite() || !next.v.allFinite() ||
        next.v.squaredNorm() > kDivergedSpeedSquared) {
      t = t_start + elapsed;
      return TrajectoryEnd::kDiverged;
    }

    double tau = h;
    std::optional<Surface> hit;
    // Both net gaps are open at the end of a step that ends more than r from the net's plane
    // on the side it started: the common case, decided without the cord's hypot.
    const bool net_far = net_side * next.p.x() > params_.ball.radius;
    for (const Surface surface : kSurfaces) {
      if (net_far && (surface == Surface::kNetPlane || surface == Surface::kNetTop)) continue;
      // A gap that is open or just closed (0: the ball touches, e.g. when it starts on the
      // surface) and closed at the end of the step is a contact; one that opens is the ball
      // leaving.
      if (Gap(surface, next, net_side) > 0.0 || Gap(surface, state, net_side) < 0.0) continue;
      const double tau_s = LocateContact(surface, state, h, net_side);
      if (tau_s <= tau && IsContact(surface, flight_.Step(state, tau_s))) {
        tau = tau_s;
        hit = surface;
      }
    }
    if (!hit) {
      state = next;
      elapsed = steps == 1.0 ? span : elapsed + h;
      t = steps == 1.0 ? t_to : t_start + elapsed;
      continue;
    }

    BallState at = flight_.Step(state, tau);
    elapsed += tau;
    t = t_start + elapsed;
    ContactEvent event;
    event.t = t;
    event.v_in = at.v;
    event.w_in = at.w;
    TrajectoryEnd end = TrajectoryEnd::kTimeLimit;
    switch (*hit) {
      case Surface::kTable: {
        at.p.z() = params_.ball.radius;  // on the surface, so the gap starts closed, not negative
        const TableContactOutcome bounce = TableContact(at.v, at.w, params_.ball, params_.table);
        if (std::abs(at.v.z()) < params_.table.min_bounce_speed) end = TrajectoryEnd::kRolling;
        at.v = bounce.v;
        at.w = bounce.w;
        event.surface = ContactSurface::kTable;
        break;
      }
      case Surface::kNetPlane:
      case Surface::kNetTop:
        event.surface = ContactSurface::kNet;
        end = TrajectoryEnd::kNet;
        break;
      case Surface::kFloor:
        at.p.z() = params_.ball.radius - params_.table.height;
        event.surface = ContactSurface::kFloor;
        end = TrajectoryEnd::kFloor;
        break;
    }
    event.p = at.p;
    event.v = at.v;
    event.w = at.w;
    if (events != nullptr) events->push_back(event);
    state = at;
    if (first_contact != nullptr) {
      *first_contact = event;
      return end;
    }
    if (end != TrajectoryEnd::kTimeLimit) return end;
    // The limit counts the prediction's contacts when they are recorded, else this call's.
    const std::size_t recorded = events != nullptr ? events->size() : ++contacts;
    if (recorded >= kMaxContacts) return TrajectoryEnd::kContactLimit;
  }
  return TrajectoryEnd::kTimeLimit;
}

void BallPredictor::Predict(const BallState& start, double t0, double t_end, double sample_dt,
                            Trajectory& out) const {
  out.Clear();
  out.sample_dt = sample_dt;
  out.samples.push_back({t0, start});
  out.last = {t0, start};
  if (!(sample_dt > 0.0) || !std::isfinite(sample_dt) || !(t_end > t0)) return;
  const auto count = static_cast<long>(std::floor((t_end - t0) / sample_dt + 1e-9));
  BallState state = start;
  double t = t0;
  for (long i = 1; i <= count; ++i) {
    out.end = Advance(state, t, t0 + static_cast<double>(i) * sample_dt, &out.events);
    if (out.end != TrajectoryEnd::kTimeLimit) break;
    out.samples.push_back({t, state});
  }
  // Contacts between the last sample and t_end belong to the prediction too.
  if (out.end == TrajectoryEnd::kTimeLimit && t < t_end) {
    out.end = Advance(state, t, t_end, &out.events);
  }
  out.last = {t, state};
}

std::optional<BallState> BallPredictor::StateAt(const Trajectory& trajectory, double t) const {
  if (trajectory.samples.empty()) return std::nullopt;
  const double t0 = trajectory.samples.front().t;
  if (t < t0 || t > trajectory.last.t) return std::nullopt;
  const std::size_t k = trajectory.samples.size() == 1
                            ? 0
                            : std::min(static_cast<std::size_t>((t - t0) / trajectory.sample_dt),
                                       trajectory.samples.size() - 1);
  BallState state = trajectory.samples[k].state;
  double at = trajectory.samples[k].t;
  if (Advance(state, at, t, nullptr) != TrajectoryEnd::kTimeLimit && at < t) return std::nullopt;
  return state;
}

std::optional<TrajectorySample> BallPredictor::FirstCrossingX(const Trajectory& trajectory,
                                                              double x_plane) const {
  const auto side = [x_plane](const BallState& s) { return s.p.x() - x_plane; };
  const auto& samples = trajectory.samples;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    // The interval from sample k to the next one, or to where the prediction stopped.
    const TrajectorySample& a = samples[k];
    const TrajectorySample& b = k + 1 < samples.size() ? samples[k + 1] : trajectory.last;
    const bool a_before = side(a.state) < 0.0;
    if (side(a.state) == 0.0) return a;
    if (side(b.state) != 0.0 && (side(b.state) < 0.0) == a_before) continue;
    // x(t) is continuous (contacts change velocities, not positions): bisect on the time
    // offset from sample a, until the bracket is within tolerance or cannot shrink further.
    double lo = 0.0;
    double hi = b.t - a.t;
    while (hi - lo > params_.integration.event_time_tolerance) {
      const double mid = 0.5 * (lo + hi);
      if (mid <= lo || mid >= hi) break;
      BallState s = a.state;
      double t = a.t;
      Advance(s, t, a.t + mid, nullptr);
      if (side(s) != 0.0 && (side(s) < 0.0) == a_before) {
        lo = mid;
      } else {
        hi = mid;
      }
    }
    BallState s = a.state;
    double t = a.t;
    Advance(s, t, a.t + hi, nullptr);
    return TrajectorySample{t, s};
  }
  return std::nullopt;
}

std::optional<ContactEvent> BallPredictor::Landing(const Trajectory& trajectory,
                                                   TableHalf half) const {
  for (const ContactEvent& event : trajectory.events) {
    if (event.surface != ContactSurface::kTable) continue;
    if ((half == TableHalf::kRobot) == (event.p.x() < 0.0)) return event;
  }
  return std::nullopt;
}

}  // namespace ace::physics
