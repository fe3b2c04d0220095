// Near time-optimal jerk-limited resets, one joint at a time.
#include "ace/control/reset_trajectory.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace ace::control {
namespace {

// A reset may exceed a limit by this fraction of it (the start is a plan's sample, which may
// itself be over by the QP's tolerance; step_planner.cpp).
constexpr double kLimitTolerance = 1e-6;
// The root of the peak velocity is found to this position error [m] or [rad]; the last sample is
// the goal itself.
constexpr double kPositionTolerance = 1e-12;
// A search that ends further than this from the goal is a failure (the last sample would jump).
constexpr double kRootTolerance = 1e-9;
constexpr int kMaxRootIterations = 100;

struct Profile {
  std::array<JerkPiece, JointReset::kMaxPieces> pieces{};
  int count = 0;

  void Add(double duration, double jerk) {
    if (duration <= 0.0) return;
    assert(count < JointReset::kMaxPieces);  // at most 3 + 3 + 3 + 1 + 3 by construction
    pieces[static_cast<std::size_t>(count++)] = {duration, jerk};
  }
  void Append(const Profile& other) {
    for (int i = 0; i < other.count; ++i) {
      const JerkPiece& piece = other.pieces[static_cast<std::size_t>(i)];
      Add(piece.duration, piece.jerk);
    }
  }
  JointSample End(JointSample s) const {
    for (int i = 0; i < count; ++i) {
      const JerkPiece& piece = pieces[static_cast<std::size_t>(i)];
      s = AfterConstantJerk(s, piece.jerk, piece.duration);
    }
    return s;
  }
};

// The fastest change from velocity v0 and acceleration a0 to velocity vt at zero acceleration
// within |qdd| <= A and |qddd| <= J: the jerk d J until the acceleration reaches its peak d a_p
// (held at a_p = A if the change needs more), then -d J down to zero. d is the sign of vt
// against the velocity reached by bringing a0 to zero at once.
void AppendVelocityChange(double v0, double a0, double vt, double A, double J, Profile& out) {
  const double free_velocity = v0 + a0 * std::abs(a0) / (2.0 * J);
  const double d = vt >= free_velocity ? 1.0 : -1.0;
  const double a = d * a0;              // the start acceleration as seen in direction d
  const double change = d * (vt - v0);  // > -a^2 / (2J) by the choice of d
  // Ramps only: the change is (2 a_p^2 - a^2) / (2J).
  double peak = std::sqrt(std::max(0.0, 0.5 * (2.0 * J * change + a * a)));
  double hold = 0.0;
  if (peak > A) {
    peak = std::max(A, a);  // a > A only by a plan's tolerance
    hold = std::max(0.0, (change - (2.0 * peak * peak - a * a) / (2.0 * J)) / peak);
  }
  out.Add((peak - a) / J, d * J);
  out.Add(hold, 0.0);
  out.Add(peak / J, -d * J);
}

// The profile with one velocity extremum v_p from `start` to rest at `goal`: to (v_p, 0), a
// cruise, to rest; v_p the root of the stopping position's miss of the goal, or +-V with the
// cruise making up the rest. With s the sign of v_free (the velocity once the start's
// acceleration is brought to zero at once), the stopping position grows with v_p on the branch
// ahead, [v_free, s V], and on the branch behind, [-s V, 0]; between 0 and v_free the joint
// decelerates twice, which can stop further than either end, so that branch is searched only
// for a goal between its ends' stops (where the others cannot reach). The first two are where
// the fastest profile lies when the goal is ahead of the stop from v_free or behind the stop
// from 0. False (and `out` unusable) when the search does not end at the goal.
bool SingleExtremumProfile(const JointSample& start, double goal, const robot::JointLimit& l,
                           Profile& out) {
  const double V = l.velocity, A = l.acceleration, J = l.jerk;
  const auto make = [&](double vp, double cruise) {
    Profile p;
    AppendVelocityChange(start.qd, start.qdd, vp, A, J, p);
    p.Add(cruise, 0.0);
    AppendVelocityChange(vp, 0.0, 0.0, A, J, p);
    return p;
  };
  const auto miss = [&](double vp) { return make(vp, 0.0).End(start).q - goal; };
  const double free_velocity =
      std::clamp(start.qd + start.qdd * std::abs(start.qdd) / (2.0 * J), -V, V);
  const double s = free_velocity >= 0.0 ? 1.0 : -1.0;
  // The branch to search: its ends and their misses, of opposite signs.
  double a = 0.0, b = 0.0, miss_a = 0.0, miss_b = 0.0;
  const double miss_free = miss(free_velocity);
  if (s * miss_free <= 0.0) {  // the goal is at or ahead of the stop from v_free
    const double miss_end = miss(s * V);
    if (s * miss_end <= 0.0) {
      out = make(s * V, -miss_end / (s * V));
      return true;
    }
    a = free_velocity, miss_a = miss_free, b = s * V, miss_b = miss_end;
  } else {
    const double miss_zero = miss(0.0);
    if (s * miss_zero >= 0.0) {  // at or behind the stop from 0
      const double miss_back = miss(-s * V);
      if (s * miss_back >= 0.0) {
        out = make(-s * V, miss_back / (s * V));
        return true;
      }
      a = -s * V, miss_a = miss_back, b = 0.0, miss_b = miss_zero;
    } else {  // between the two stops
      a = 0.0, miss_a = miss_zero, b = free_velocity, miss_b = miss_free;
    }
  }
  // Illinois regula falsi on the bracket (lo's miss <= 0 <= hi's): superlinear.
  double lo = a, miss_lo = miss_a, hi = b, miss_hi = miss_b;
  if (miss_lo > 0.0) {
    std::swap(lo, hi);
    std::swap(miss_lo, miss_hi);
  }
  // From the end nearer the goal: a goal on an end's stop (to rounding) is that end, not a
  // bisection towards it.
  double vp = std::abs(miss_hi) < std::abs(miss_lo) ? hi : lo;
  double m = std::abs(miss_hi) < std::abs(miss_lo) ? miss_hi : miss_lo;
  int side = 0;
  for (int i = 0; i < kMaxRootIterations && std::abs(m) > kPositionTolerance; ++i) {
    vp = (lo * miss_hi - hi * miss_lo) / (miss_hi - miss_lo);
    if (!(vp > std::min(lo, hi) && vp < std::max(lo, hi))) vp = 0.5 * (lo + hi);
    m = miss(vp);
    if (std::abs(hi - lo) <= 1e-15 * V) break;
    if (m < 0.0) {
      lo = vp;
      miss_lo = m;
      if (side < 0) miss_hi *= 0.5;
      side = -1;
    } else {
      hi = vp;
      miss_hi = m;
      if (side > 0) miss_lo *= 0.5;
      side = 1;
    }
  }
  out = make(vp, 0.0);
  return std::abs(m) <= kRootTolerance;
}

// Bounds a profile must keep.
struct Bounds {
  double q_min, q_max, v_max, a_max;
};

// The limits with their tolerance, widened by `slack` in position and velocity.
Bounds LimitBounds(const robot::JointLimit& l, double q_slack, double v_slack) {
  const double range = l.position_max - l.position_min;
  return {l.position_min - kLimitTolerance * range - q_slack,
          l.position_max + kLimitTolerance * range + q_slack,
          l.velocity * (1.0 + kLimitTolerance) + v_slack, l.acceleration * (1.0 + kLimitTolerance)};
}

// Every state of pieces [first, last) of the profile, from `s` at the start of `first`, within
// the bounds: at the pieces' ends and at the interior extrema, of the velocity where the
// acceleration crosses zero and of the position where the velocity does. Returns false or
// leaves `s` at the end of `last`.
bool WithinBounds(JointSample& s, const Profile& p, int first, int last, const Bounds& b) {
  const auto ok = [&](const JointSample& x) {
    return x.q >= b.q_min && x.q <= b.q_max && std::abs(x.qd) <= b.v_max &&
           std::abs(x.qdd) <= b.a_max;
  };
  if (!ok(s)) return false;
  for (int i = first; i < last; ++i) {
    const JerkPiece& piece = p.pieces[static_cast<std::size_t>(i)];
    const double j = piece.jerk, T = piece.duration;
    double extrema[3];  // acceleration zero, then velocity zero (qd + qdd t + j t^2 / 2 = 0)
    int count = 0;
    if (j != 0.0) {
      extrema[count++] = -s.qdd / j;
      const double disc = s.qdd * s.qdd - 2.0 * j * s.qd;
      if (disc >= 0.0) {
        const double r = std::sqrt(disc);
        extrema[count++] = (-s.qdd - r) / j;
        extrema[count++] = (-s.qdd + r) / j;
      }
    } else if (s.qdd != 0.0) {
      extrema[count++] = -s.qd / s.qdd;
    }
    for (int e = 0; e < count; ++e) {
      if (extrema[e] > 0.0 && extrema[e] < T && !ok(AfterConstantJerk(s, j, extrema[e]))) {
        return false;
      }
    }
    s = AfterConstantJerk(s, j, T);
    if (!ok(s)) return false;
  }
  return true;
}

double Duration(const Profile& p) {
  double t = 0.0;
  for (int i = 0; i < p.count; ++i)
    t += p.pieces[static_cast<std::size_t>(i)].duration;
  return t;
}

}  // namespace

bool JointReset::Plan(const JointSample& start, double goal, const robot::JointLimit& limits,
                      double period) {
  if (!(goal >= limits.position_min && goal <= limits.position_max) || !(period > 0.0)) {
    return false;
  }
  const Bounds strict = LimitBounds(limits, 0.0, 0.0);
  Profile profile;
  JointSample s = start;
  if (!SingleExtremumProfile(start, goal, limits, profile) ||
      !WithinBounds(s, profile, 0, profile.count, strict)) {
    // The goal is in the strip between the least excursion any stop makes towards a limit and
    // that limit, or the start is on the boundary of S, which keeps the limits at the samples
    // only (between them a continuous stop may then exceed the velocity by up to J h^2 / 8 and
    // the position by A h^2 / 8: an extremum half a period from the samples around it). Stop with
    // the least excursion towards the limit, allowed that much: decelerate as hard as possible
    // until the velocity is zero, which the change to v_r = -A^2 / (2J) (against the heading)
    // does exactly where A^2 / (2J) <= V (every default joint; otherwise it reverses at -V a
    // little less hard than it could, still checked), come to rest behind, and go from rest,
    // monotonically to the goal. The heading is the start's velocity's; where the acceleration
    // reverses it, the other way may be the one that keeps the limits.
    const double h2 = period * period / 8.0;
    const Bounds stopping = LimitBounds(limits, limits.acceleration * h2, limits.jerk * h2);
    const double reverse =
        std::min(limits.velocity, limits.acceleration * limits.acceleration / (2.0 * limits.jerk));
    const double first = start.qd < 0.0 ? -1.0 : 1.0;
    bool found = false;
    for (const double heading : {first, -first}) {
      profile = {};
      AppendVelocityChange(start.qd, start.qdd, -heading * reverse, limits.acceleration,
                           limits.jerk, profile);
      AppendVelocityChange(-heading * reverse, 0.0, 0.0, limits.acceleration, limits.jerk, profile);
      const int stop = profile.count;
      JointSample rest = profile.End(start);
      rest.qd = 0.0;  // rounding
      rest.qdd = 0.0;
      if (!(rest.q >= limits.position_min && rest.q <= limits.position_max)) continue;
      Profile go;
      if (!SingleExtremumProfile(rest, goal, limits, go)) continue;
      profile.Append(go);
      s = start;
      if (WithinBounds(s, profile, 0, stop, stopping) &&
          WithinBounds(s, profile, stop, profile.count, strict)) {
        found = true;
        break;
      }
    }
    if (!found) return false;
  }
  start_ = start;
  goal_ = goal;
  std::copy(profile.pieces.begin(), profile.pieces.end(), pieces_.begin());
  count_ = profile.count;
  duration_ = Duration(profile);
  return true;
}

JointSample JointReset::At(double t) const {
  JointSample s = start_;
  for (const JerkPiece& piece : pieces()) {
    if (t <= piece.duration) return AfterConstantJerk(s, piece.jerk, std::max(t, 0.0));
    s = AfterConstantJerk(s, piece.jerk, piece.duration);
    t -= piece.duration;
  }
  return {goal_, 0.0, 0.0};
}

void JointReset::Sample(double dt, std::span<JointSample> out) const {
  int piece = 0;
  double piece_start = 0.0;  // time of the piece's start
  JointSample s = start_;    // the state there
  for (std::size_t k = 0; k < out.size(); ++k) {
    const double t = static_cast<double>(k + 1) * dt;
    while (piece < count_ && t > piece_start + pieces_[static_cast<std::size_t>(piece)].duration) {
      const JerkPiece& p = pieces_[static_cast<std::size_t>(piece)];
      s = AfterConstantJerk(s, p.jerk, p.duration);
      piece_start += p.duration;
      ++piece;
    }
    out[k] = piece < count_ ? AfterConstantJerk(s, pieces_[static_cast<std::size_t>(piece)].jerk,
                                                t - piece_start)
                            : JointSample{goal_, 0.0, 0.0};
  }
}

bool ResetTrajectory::Plan(std::span<const JointSample> start, std::span<const double> goal,
                           const robot::JointLimits& limits, double period) {
  if (start.size() != joints_.size() || goal.size() != joints_.size() ||
      limits.size() != joints_.size()) {
    return false;
  }
  for (std::size_t j = 0; j < joints_.size(); ++j) {
    if (!joints_[j].Plan(start[j], goal[j], limits.joints[j], period)) return false;
  }
  return true;
}

double ResetTrajectory::duration() const {
  double t = 0.0;
  for (const JointReset& joint : joints_)
    t = std::max(t, joint.duration());
  return t;
}

double MaxResetDuration(const robot::JointLimit& l) {
  // (Over 2.8e5 accepted random plans from states of S biased towards the limits, the longest
  // took 0.90 of this; states outside S can need more, and Plan refuses them.)
  const double V = l.velocity, A = l.acceleration, J = l.jerk;
  Profile braking;  // from the worst corner of the box: full speed, still accelerating
  AppendVelocityChange(V, A, 0.0, A, J, braking);
  // Rest to rest over the whole range; V/A + A/J bounds the ramps' time beyond the cruise's
  // whether or not they reach A, doubled for a reset that reverses from the braking state.
  return Duration(braking) + (l.position_max - l.position_min) / V + 2.0 * (V / A + A / J);
}

}  // namespace ace::control
