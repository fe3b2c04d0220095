// The feasible-action mapper: the safe set S of a linear braking law, the polygon of two-piece
// witnesses, and the velocity-first map of the action box onto it (docs/control.md).
#include "ace/control/action_mapper.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/LU>

namespace ace::control {
namespace {

// S is tightened by this for the terminal state (a fraction of the limits), so that round-off in
// the polygon and the QP's tolerance (an inactive terminal-acceleration bound may be exceeded by
// 1e-6 per second squared, under 1e-7 of any default acceleration limit) cannot put a plan's
// end outside S; the start state is tested without it.
constexpr double kMargin = 1e-7;
// The position cuts of F are this fraction of the range inside S's boundary (Region()).
constexpr double kCutDepth = 1e-5;
constexpr int kMaxCuts = 64;
// The braking law's state has converged when |Acl^s| is below this.
constexpr double kConverged = 1e-13;
constexpr int kMaxBrakingSteps = 4000;
// The law is at rest when |qd| and |qdd| are below this fraction of their limits.
constexpr double kRest = 1e-9;

// Counter-clockwise convex hull (Andrew's monotone chain); collinear points dropped.
std::vector<Eigen::Vector2d> ConvexHull(std::vector<Eigen::Vector2d> points) {
  std::sort(points.begin(), points.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  if (points.size() < 3) return points;
  const auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a,
                        const Eigen::Vector2d& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  std::vector<Eigen::Vector2d> hull(2 * points.size());
  std::size_t k = 0;
  for (const auto& p : points) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], p) <= 0.0)
      --k;
    hull[k++] = p;
  }
  for (std::size_t i = points.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && cross(hull[k - 2], hull[k - 1], points[i]) <= 0.0)
      --k;
    hull[k++] = points[i];
  }
  hull.resize(k - 1);
  return hull;
}

// A half-plane n . u <= b of the witness parameters u = (j1, j2) / J.
struct HalfPlane {
  Eigen::Vector2d n;
  double b;
};

// Clips the convex polygon (in, count) by h into out (room for `capacity` vertices; a clip adds
// at most one in exact arithmetic, and round-off near a line through vertices may add more, so
// the output stops at the capacity); returns the new count.
int Clip(const Eigen::Vector2d* in, int count, const HalfPlane& h, Eigen::Vector2d* out,
         int capacity) {
  int size = 0;
  for (int i = 0; i < count && size < capacity; ++i) {
    const Eigen::Vector2d& p = in[i];
    const Eigen::Vector2d& q = in[(i + 1) % count];
    const double dp = h.n.dot(p) - h.b;
    const double dq = h.n.dot(q) - h.b;
    if (dp <= 0.0) out[size++] = p;
    if (size < capacity && ((dp < 0.0 && dq > 0.0) || (dp > 0.0 && dq < 0.0))) {
      out[size++] = p + (dp / (dp - dq)) * (q - p);
    }
  }
  return size;
}

// The convex hull of the counter-clockwise convex polygon (poly, count) and the point p, written
// back into poly (scratch: room for `capacity` vertices); returns the new count. The edges that
// see p (p strictly on their outer side) form one chain; its inner vertices give way to p.
int AddToConvexPolygon(Eigen::Vector2d* poly, int count, const Eigen::Vector2d& p,
                       Eigen::Vector2d* scratch, int capacity) {
  if (count == 0) {
    poly[0] = p;
    return 1;
  }
  const auto sees = [&](int i) {  // edge i, from vertex i to i + 1
    const Eigen::Vector2d& a = poly[i];
    const Eigen::Vector2d& b = poly[(i + 1) % count];
    return (b.x() - a.x()) * (p.y() - a.y()) - (b.y() - a.y()) * (p.x() - a.x()) < 0.0;
  };
  if (count < 3) {  // a point or a segment: the hull of at most three points
    scratch[0] = poly[0];
    int size = 1;
    if (count == 2) scratch[size++] = poly[1];
    scratch[size++] = p;
    if (size == 3 && (scratch[1] - scratch[0]).x() * (p - scratch[0]).y() -
                             (scratch[1] - scratch[0]).y() * (p - scratch[0]).x() <
                         0.0) {
      std::swap(scratch[1], scratch[2]);  // counter-clockwise
    }
    std::copy(scratch, scratch + size, poly);
    return size;
  }
  int first = -1;  // the first edge of the visible chain: it sees p, the one before does not
  for (int i = 0; i < count; ++i) {
    if (sees(i) && !sees((i + count - 1) % count)) {
      first = i;
      break;
    }
  }
  if (first < 0) return count;  // inside (or every edge sees p: impossible for a convex polygon)
  int last = first;             // the last edge of the chain
  while (sees((last + 1) % count) && (last + 1) % count != first)
    last = (last + 1) % count;
  // Keep vertex last + 1 around to vertex first (the chain's ends), then p.
  int size = 0;
  for (int i = (last + 1) % count;; i = (i + 1) % count) {
    if (size < capacity - 1) scratch[size++] = poly[i];
    if (i == first) break;
  }
  scratch[size++] = p;
  std::copy(scratch, scratch + size, poly);
  return size;
}

// a = -1 gives lo and a = 1 gives hi exactly.
double Lerp(Interval range, double a) {
  return 0.5 * (1.0 - a) * range.lo + 0.5 * (1.0 + a) * range.hi;
}

}  // namespace

namespace detail {

namespace {

// A monotone stand-in for atan2(y, x) in [0, 4) ("diamond angle"): one division instead of an
// atan2, enough to order directions. 0 for the zero vector.
double PseudoAngle(double x, double y) {
  const double sum = std::abs(x) + std::abs(y);
  if (!(sum > 0.0)) return 0.0;
  if (y >= 0.0) return x >= 0.0 ? y / sum : 1.0 - x / sum;
  return x < 0.0 ? 2.0 - y / sum : 3.0 + x / sum;
}

}  // namespace

SupportPolygon::SupportPolygon(std::vector<Eigen::Vector2d> hull) {
  const std::size_t n = hull.size();
  if (n == 0) throw std::invalid_argument("SupportPolygon: no vertices");
  std::vector<double> angles(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d edge = hull[(i + 1) % n] - hull[i];
    angles[i] = PseudoAngle(edge.y(), -edge.x());  // the outward normal (edge.y, -edge.x)
  }
  // Start at the edge of the smallest angle, so that the angles increase (one turn in all).
  const std::size_t first =
      static_cast<std::size_t>(std::min_element(angles.begin(), angles.end()) - angles.begin());
  for (std::size_t i = 0; i < n; ++i) {
    vertices_.push_back(hull[(first + i) % n]);
    normal_angles_.push_back(angles[(first + i) % n]);
  }
  lower_ = upper_ = vertices_.front();
  for (const auto& v : vertices_) {
    lower_ = lower_.cwiseMin(v);
    upper_ = upper_.cwiseMax(v);
  }
}

double SupportPolygon::Bound(const Eigen::Vector2d& w) const {
  return std::max(lower_.x() * w.x(), upper_.x() * w.x()) +
         std::max(lower_.y() * w.y(), upper_.y() * w.y());
}

double SupportPolygon::Max(const Eigen::Vector2d& w, int* vertex) const {
  const int n = static_cast<int>(vertices_.size());
  int best = 0;
  if (n > 2) {
    double phi = PseudoAngle(w.x(), w.y());
    if (phi < normal_angles_.front()) phi += 4.0;
    const int i =
        static_cast<int>(std::lower_bound(normal_angles_.begin(), normal_angles_.end(), phi) -
                         normal_angles_.begin());
    best = i == n ? 0 : i;
  }
  // The vertex found and its neighbours: a direction on a normal's angle is supported by both
  // ends of that edge, and the angles carry round-off.
  double value = vertices_[static_cast<std::size_t>(best)].dot(w);
  const int centre = best;
  for (const int j : {(centre + n - 1) % n, (centre + 1) % n}) {
    const double v = vertices_[static_cast<std::size_t>(j)].dot(w);
    if (v > value) {
      value = v;
      best = j;
    }
  }
  if (vertex != nullptr) *vertex = best;
  return value;
}

}  // namespace detail

const char* ToString(MapStatus status) {
  switch (status) {
    case MapStatus::kOk:
      return "ok";
    case MapStatus::kOutOfRange:
      return "out_of_range";
    case MapStatus::kEmptyRegion:
      return "empty_region";
  }
  return "unknown";
}

Interval FeasibleRegion::Slice(double qd) const {
  Interval slice{1.0, -1.0};
  if (empty() || qd < velocity.lo || qd > velocity.hi) return slice;
  bool found = false;
  const auto include = [&](double q) {
    slice.lo = found ? std::min(slice.lo, q) : q;
    slice.hi = found ? std::max(slice.hi, q) : q;
    found = true;
  };
  for (int i = 0; i < size; ++i) {
    const Eigen::Vector2d& p = vertices[static_cast<std::size_t>(i)];
    const Eigen::Vector2d& q = vertices[static_cast<std::size_t>((i + 1) % size)];
    if (p.y() == qd) include(p.x());
    if ((p.y() < qd && q.y() > qd) || (p.y() > qd && q.y() < qd)) {
      include(p.x() + (qd - p.y()) / (q.y() - p.y()) * (q.x() - p.x()));
    }
  }
  return slice;
}

JointActionMapper::JointActionMapper(const robot::JointLimit& limits, int segments, double period)
    : limits_(limits), segments_(segments), period_(period) {
  JointConstraintSet check(limits);  // validates the limits
  if (!std::isfinite(limits.jerk)) {
    throw std::invalid_argument("JointActionMapper: joint '" + limits.name +
                                "' needs a finite jerk limit");
  }
  if (segments < 2 || segments % 2 != 0 || !(period > 0.0)) {
    throw std::invalid_argument("JointActionMapper: need an even number of segments and a period");
  }
  horizon_ = segments * period;
  half_ = 0.5 * horizon_;
  for (int k = 1; k <= segments; ++k) {
    const double t = k * period;
    const double s = t - half_;
    if (k * 2 <= segments) {
      gain1_.emplace_back(t * t * t / 6.0, t * t / 2.0, t);
      gain2_.emplace_back(0.0, 0.0, 0.0);
    } else {
      gain1_.emplace_back(
          half_ * half_ * half_ / 6.0 + half_ * half_ * s / 2.0 + half_ * s * s / 2.0,
          half_ * half_ / 2.0 + half_ * s, half_);
      gain2_.emplace_back(s * s * s / 6.0, s * s / 2.0, s);
    }
  }
  // The braking pole: a coarse search over rho, then a finer one around the best, each
  // candidate's S from every fourth braking sample (enough to rank them); then S in full.
  constexpr int kSearchStride = 4;
  double best_rho = 0.0;
  double best_volume = -1.0;
  const auto consider = [&](double rho) {
    const double volume = BuildSafeSet(rho, kSearchStride).volume;
    if (volume > best_volume) {
      best_volume = volume;
      best_rho = rho;
    }
  };
  for (int i = 0; i <= 9; ++i)
    consider(0.1 * i);
  const double coarse = best_rho;
  for (int i = -4; i <= 4; ++i) {
    const double rho = coarse + 0.01 * i;
    if (i != 0 && rho >= 0.0 && rho <= 0.95) consider(rho);
  }
  SafeSet best = BuildSafeSet(best_rho, 1);
  rho_ = best_rho;
  k_ = best.k;
  // The terminal (q, qd) of the witness u = (j1, j2) / J is free motion + G u.
  const double J = limits_.jerk;
  Eigen::Matrix2d terminal;
  terminal << J * gain1_.back()(0), J * gain2_.back()(0), J * gain1_.back()(1),
      J * gain2_.back()(1);
  witness_from_terminal_ = terminal.inverse();
  va_ = std::move(best.va);
  position_ = detail::SupportPolygon(std::move(best.position));
}

JointActionMapper::SafeSet JointActionMapper::BuildSafeSet(double rho, int stride) const {
  const double ts = horizon_;
  const double h = period_;
  const double V = limits_.velocity;
  const double A = limits_.acceleration;
  const double J = limits_.jerk;
  SafeSet set;
  // Pole placement for a constant jerk per horizon: the closed loop on (qd, qdd) has the double
  // eigenvalue rho.
  const double k1 = (1.0 - rho) * (1.0 - rho) / (ts * ts);
  const double k2 = (1.0 - rho) * (3.0 + rho) / (2.0 * ts);
  set.k = Eigen::Vector2d(k1, k2);
  const double c00 = 1.0 - k1 * ts * ts / 2.0, c01 = ts - k2 * ts * ts / 2.0;
  const double c10 = -k1 * ts, c11 = 1.0 - k2 * ts;
  // Every sample of the braking from x0 = (qd, qdd) is linear in x0: the (qd, qdd) limits give
  // points p with p . x0 <= 1 (both signs), the positions points c with the displacement c . x0.
  // Written in scalars: these loops run some 10^4 times per candidate pole (and unoptimised in
  // the sanitizer build).
  std::vector<Eigen::Vector2d> va{{1.0 / V, 0.0}, {-1.0 / V, 0.0}, {0.0, 1.0 / A}, {0.0, -1.0 / A}};
  std::vector<Eigen::Vector2d> position{{0.0, 0.0}};
  // row (r0, r1) times Acl^s = [[p00, p01], [p10, p11]].
  double p00 = 1.0, p01 = 0.0, p10 = 0.0, p11 = 1.0;
  const auto add_va = [&](double r0, double r1, double limit) {
    const double x = (r0 * p00 + r1 * p10) / limit;
    const double y = (r0 * p01 + r1 * p11) / limit;
    va.emplace_back(x, y);
    va.emplace_back(-x, -y);
  };
  double d0 = 0.0, d1 = 0.0;  // the displacement coefficients before horizon s
  const double e0 = ts - ts * ts * ts / 6.0 * k1;
  const double e1 = ts * ts / 2.0 - ts * ts * ts / 6.0 * k2;
  for (int s = 0; s < kMaxBrakingSteps; ++s) {
    if (std::max({std::abs(p00), std::abs(p01), std::abs(p10), std::abs(p11)}) <= kConverged) break;
    add_va(-k1, -k2, J);
    for (int i = stride; i <= segments_; i += stride) {
      const double t = i * h;
      add_va(1.0 - t * t / 2.0 * k1, t - t * t / 2.0 * k2, V);
      const double r0 = t - t * t * t / 6.0 * k1;
      const double r1 = t * t / 2.0 - t * t * t / 6.0 * k2;
      position.emplace_back(d0 + r0 * p00 + r1 * p10, d1 + r0 * p01 + r1 * p11);
    }
    d0 += e0 * p00 + e1 * p10;
    d1 += e0 * p01 + e1 * p11;
    const double n00 = c00 * p00 + c01 * p10, n01 = c00 * p01 + c01 * p11;
    const double n10 = c10 * p00 + c11 * p10, n11 = c10 * p01 + c11 * p11;
    p00 = n00, p01 = n01, p10 = n10, p11 = n11;
    add_va(0.0, 1.0, A);
  }
  // Where the braking converges to: e (I - Acl)^-1.
  {
    const double m00 = 1.0 - c00, m01 = -c01, m10 = -c10, m11 = 1.0 - c11;
    const double det = m00 * m11 - m01 * m10;
    position.emplace_back((e0 * m11 - e1 * m10) / det, (-e0 * m01 + e1 * m00) / det);
  }
  set.va = ConvexHull(std::move(va));
  set.position = ConvexHull(std::move(position));
  // The volume of S over the box |qd| <= V, |qdd| <= A, by the midpoint rule.
  const detail::SupportPolygon support(set.position);
  constexpr int kGrid = 24;
  const double range = limits_.position_max - limits_.position_min;
  double sum = 0.0;
  for (int i = 0; i < kGrid; ++i) {
    for (int j = 0; j < kGrid; ++j) {
      const Eigen::Vector2d x(V * (2.0 * (i + 0.5) / kGrid - 1.0),
                              A * (2.0 * (j + 0.5) / kGrid - 1.0));
      bool inside = true;
      for (const auto& p : set.va)
        inside = inside && p.dot(x) <= 1.0;
      if (!inside) continue;
      sum += std::max(0.0, range - (support.Max(x) + support.Max(-x)));
    }
  }
  set.volume = sum * (2.0 * V / kGrid) * (2.0 * A / kGrid);
  return set;
}

void JointActionMapper::Region(const JointSample& x0, FeasibleRegion& region) const {
  const double V = limits_.velocity;
  const double A = limits_.acceleration;
  const double J = limits_.jerk;
  const double qmin = limits_.position_min;
  const double qmax = limits_.position_max;
  std::array<Eigen::Vector2d, FeasibleRegion::kCapacity> buffer;
  Eigen::Vector2d* current = region.vertices.data();
  Eigen::Vector2d* next = buffer.data();
  current[0] = {-1.0, -1.0};
  current[1] = {1.0, -1.0};
  current[2] = {1.0, 1.0};
  current[3] = {-1.0, 1.0};
  int count = 4;
  const auto clip = [&](const Eigen::Vector2d& n, double b) {
    if (count == 0) return;
    bool inside = true;
    for (int i = 0; i < count && inside; ++i)
      inside = n.dot(current[i]) <= b;
    if (inside) return;
    count = Clip(current, count, {n, b}, next, FeasibleRegion::kCapacity);
    std::swap(current, next);
  };
  // Response of a state component at sample k to u = (j1, j2) / J.
  const auto response = [&](int k, int component) {
    return Eigen::Vector2d(J * gain1_[static_cast<std::size_t>(k)](component),
                           J * gain2_[static_cast<std::size_t>(k)](component));
  };
  const int T = segments_;
  for (int k = 0; k < T; ++k) {
    const double t = (k + 1) * period_;
    const double fq = x0.q + x0.qd * t + 0.5 * x0.qdd * t * t;
    const double fv = x0.qd + x0.qdd * t;
    const Eigen::Vector2d nq = response(k, 0);
    const Eigen::Vector2d nv = response(k, 1);
    clip(nq, qmax - fq);
    clip(-nq, fq - qmin);
    clip(nv, V - fv);
    clip(-nv, fv + V);
    if (2 * (k + 1) == T || k + 1 == T) {  // the acceleration is linear on each piece
      const Eigen::Vector2d na = response(k, 2);
      clip(na, A - x0.qdd);
      clip(-na, x0.qdd + A);
    }
  }
  // The terminal state in S, tightened by the margin.
  const double t = horizon_;
  const Eigen::Vector3d free(x0.q + x0.qd * t + 0.5 * x0.qdd * t * t, x0.qd + x0.qdd * t, x0.qdd);
  const Eigen::Vector2d nq = response(T - 1, 0);
  const Eigen::Vector2d nv = response(T - 1, 1);
  const Eigen::Vector2d na = response(T - 1, 2);
  for (const auto& p : va_) {
    clip(p.x() * nv + p.y() * na, 1.0 - kMargin - p.x() * free(1) - p.y() * free(2));
  }
  // The positions of the braking from it, by cutting planes: while a vertex of the polygon
  // violates a braking sample's limit, clip by the half-plane of the sample it violates most,
  // moved kCutDepth of the range inwards, so that the cuts follow S's curved boundary with few
  // facets instead of one per sample (F loses at most that sliver). Beyond kMaxCuts every
  // sample's exact half-plane is clipped by.
  const double room = kMargin * (qmax - qmin);
  const double depth = kCutDepth * (qmax - qmin);
  const auto offset = [&](const Eigen::Vector2d& c) {
    return free(0) + c.x() * free(1) + c.y() * free(2);
  };
  const auto normal = [&](const Eigen::Vector2d& c) { return nq + c.x() * nv + c.y() * na; };
  const auto& samples = position_.vertices();
  for (const double side : {1.0, -1.0}) {  // upper, then lower position limit
    const double limit = side > 0.0 ? qmax - room : -(qmin + room);
    int cuts = 0;
    for (; cuts < kMaxCuts && count > 0; ++cuts) {
      double worst = 0.0;
      int worst_sample = -1;
      for (int i = 0; i < count; ++i) {
        const Eigen::Vector2d w(free(1) + nv.dot(current[i]), free(2) + na.dot(current[i]));
        const double q = side * (free(0) + nq.dot(current[i]));
        if (q + position_.Bound(side * w) <= limit) continue;  // the common case, cheaply
        int sample = 0;
        const double value = q + position_.Max(side * w, &sample) - limit;
        if (value > worst) {
          worst = value;
          worst_sample = sample;
        }
      }
      if (worst_sample < 0) break;
      // That sample's own half-plane, side (q + c . x) <= limit, moved in by the depth.
      const Eigen::Vector2d& c = samples[static_cast<std::size_t>(worst_sample)];
      clip(side * normal(c), limit - depth - side * offset(c));
    }
    if (cuts == kMaxCuts) {
      for (const auto& c : samples)
        clip(side * normal(c), limit - side * offset(c));
    }
  }
  // The cuts stop short of S's boundary, so they may have cut off the braking law's own horizon,
  // the witness that keeps F from ever being empty. It is feasible whenever x0 is in S (its
  // samples are S's first rows, its end is in S by invariance), and the feasible set is convex:
  // put it back by taking the hull with it.
  const double braking = BrakingJerk(x0) / J;  // the same jerk over both pieces
  if (std::abs(braking) <= 1.0 && InSafeSet(x0)) {
    count = AddToConvexPolygon(current, count, Eigen::Vector2d(braking, braking), next,
                               FeasibleRegion::kCapacity);
  }
  // To (q, qd) at the end of the horizon.
  region.size = count;
  region.velocity = {1.0, -1.0};
  double area = 0.0;
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector2d u = current[i];
    const Eigen::Vector2d v(free(0) + nq.dot(u), free(1) + nv.dot(u));
    region.vertices[static_cast<std::size_t>(i)] = v;
  }
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector2d& p = region.vertices[static_cast<std::size_t>(i)];
    const Eigen::Vector2d& q = region.vertices[static_cast<std::size_t>((i + 1) % count)];
    area += p.x() * q.y() - q.x() * p.y();
    region.velocity.lo = i == 0 ? p.y() : std::min(region.velocity.lo, p.y());
    region.velocity.hi = i == 0 ? p.y() : std::max(region.velocity.hi, p.y());
  }
  // A region without area (or a velocity range below round-off) cannot carry a bijection.
  if (count < 3 || !(region.velocity.hi - region.velocity.lo > 1e-12 * V) ||
      !(0.5 * area > 1e-18 * V * (qmax - qmin))) {
    region.size = 0;
  }
}

MapStatus JointActionMapper::Map(const JointSample& start, double a_q, double a_qd,
                                 MappedTarget& out) const {
  FeasibleRegion region;
  Region(start, region);
  return Map(start, region, a_q, a_qd, out);
}

MapStatus JointActionMapper::Map(const JointSample& start, const FeasibleRegion& region, double a_q,
                                 double a_qd, MappedTarget& out) const {
  if (!(std::abs(a_q) <= 1.0) || !(std::abs(a_qd) <= 1.0)) return MapStatus::kOutOfRange;
  if (region.empty()) return MapStatus::kEmptyRegion;
  const double qd = std::clamp(Lerp(region.velocity, a_qd), region.velocity.lo, region.velocity.hi);
  Interval slice = region.Slice(qd);
  if (slice.empty()) return MapStatus::kEmptyRegion;
  const double q = std::clamp(Lerp(slice, a_q), slice.lo, slice.hi);
  // The witness: the two jerks that reach (q, qd), and its terminal acceleration.
  const double t = horizon_;
  const Eigen::Vector2d rhs(q - (start.q + start.qd * t + 0.5 * start.qdd * t * t),
                            qd - (start.qd + start.qdd * t));
  const Eigen::Vector2d u = witness_from_terminal_ * rhs;
  out.q = q;
  out.qd = qd;
  out.witness_qdd = start.qdd + limits_.jerk * (gain1_.back()(2) * u(0) + gain2_.back()(2) * u(1));
  out.qdd = SafeAccelerations(q, qd);
  // The witness is in S up to round-off: keep it admissible whatever the last bits say (where
  // the interval is that one point, round-off may have emptied it).
  if (out.qdd.empty()) {
    out.qdd = {out.witness_qdd, out.witness_qdd};
  } else {
    out.qdd.lo = std::min(out.qdd.lo, out.witness_qdd);
    out.qdd.hi = std::max(out.qdd.hi, out.witness_qdd);
  }
  return MapStatus::kOk;
}

MapStatus JointActionMapper::Inverse(const JointSample& start, double q, double qd, double& a_q,
                                     double& a_qd) const {
  FeasibleRegion region;
  Region(start, region);
  if (region.empty()) return MapStatus::kEmptyRegion;
  // Map() rounds its results: accept them a few ulps outside F.
  const double slack_qd = 1e-12 * limits_.velocity;
  const double slack_q = 1e-12 * (limits_.position_max - limits_.position_min);
  if (!(qd >= region.velocity.lo - slack_qd && qd <= region.velocity.hi + slack_qd)) {
    return MapStatus::kOutOfRange;
  }
  const double v = std::clamp(qd, region.velocity.lo, region.velocity.hi);
  const Interval slice = region.Slice(v);
  if (slice.empty() || !(q >= slice.lo - slack_q && q <= slice.hi + slack_q)) {
    return MapStatus::kOutOfRange;
  }
  a_qd = 2.0 * (v - region.velocity.lo) / (region.velocity.hi - region.velocity.lo) - 1.0;
  a_q = slice.hi > slice.lo
            ? std::clamp(2.0 * (q - slice.lo) / (slice.hi - slice.lo) - 1.0, -1.0, 1.0)
            : 0.0;
  return MapStatus::kOk;
}

bool JointActionMapper::InSafeSet(const JointSample& x, double tolerance) const {
  const Eigen::Vector2d va(x.qd, x.qdd);
  for (const auto& p : va_) {
    if (p.dot(va) > 1.0 + tolerance) return false;
  }
  const double slack = tolerance * (limits_.position_max - limits_.position_min);
  const auto below = [&](double q, const Eigen::Vector2d& w, double limit) {
    return q + position_.Bound(w) <= limit || q + position_.Max(w) <= limit;
  };
  return below(x.q, va, limits_.position_max + slack) &&
         below(-x.q, -va, -(limits_.position_min - slack));
}

Interval JointActionMapper::SafeAccelerations(double q, double qd) const {
  Interval range{-limits_.acceleration, limits_.acceleration};
  // coefficient * a <= rest; the constraints without a (the velocity limit) are the region's.
  const auto bound = [&](double coefficient, double rest) {
    if (coefficient > 0.0) {
      range.hi = std::min(range.hi, rest / coefficient);
    } else if (coefficient < 0.0) {
      range.lo = std::max(range.lo, rest / coefficient);
    }
  };
  for (const auto& p : va_)
    bound(p.y(), 1.0 - kMargin - p.x() * qd);
  // The positions: g(a) = max_c c . (qd, a) is convex and piecewise linear, and the admissible a
  // are those with q + g(a) <= q_max (and likewise for the lower limit with -c). Newton from the
  // inadmissible end converges monotonically onto the boundary, one vertex of the polygon per
  // step, exactly at the piece that crosses it.
  const double room = kMargin * (limits_.position_max - limits_.position_min);
  for (const double side : {1.0, -1.0}) {
    const double limit =
        side > 0.0 ? limits_.position_max - room - q : q - limits_.position_min - room;
    for (const double end : {1.0, -1.0}) {  // lower range.hi, then raise range.lo
      double a = end > 0.0 ? range.hi : range.lo;
      int previous = -1;
      bool settled = false;
      for (int iteration = 0; iteration < 64 && !range.empty() && !settled; ++iteration) {
        const Eigen::Vector2d w = side * Eigen::Vector2d(qd, a);
        if (position_.Bound(w) <= limit) {  // admissible, cheaply
          settled = true;
          break;
        }
        int vertex = 0;
        const double g = position_.Max(w, &vertex);
        if (g <= limit || vertex == previous) {  // admissible, or on this piece's root
          settled = true;
          break;
        }
        previous = vertex;
        const Eigen::Vector2d& c = position_.vertices()[static_cast<std::size_t>(vertex)];
        // side (c_x qd + c_y a') = limit on this piece.
        const double slope = side * c.y();
        if (slope * end <= 0.0) {  // this piece does not cross back: nothing admissible
          range = {1.0, -1.0};
          break;
        }
        a = (limit - side * c.x() * qd) / slope;
        (end > 0.0 ? range.hi : range.lo) = a;
      }
      // Not settled within the cap: this end is not known to be admissible (Map() then keeps
      // the witness's acceleration alone).
      if (!settled && !range.empty()) range = {1.0, -1.0};
    }
  }
  return range;
}

double JointActionMapper::BrakingDistance(double qd) const {
  return position_.Max(Eigen::Vector2d(std::abs(qd), 0.0));
}

bool JointActionMapper::AtRest(const JointSample& x) const {
  return std::abs(x.qd) < kRest * limits_.velocity &&
         std::abs(x.qdd) < kRest * limits_.acceleration;
}

bool JointActionMapper::Brake(const JointSample& x, std::span<JointSample> out) const {
  JointSample s = x;
  double jerk = 0.0;
  bool rest = false;
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (i % static_cast<std::size_t>(segments_) == 0) {
      rest = rest || AtRest(s);
      jerk = rest ? 0.0 : BrakingJerk(s);
      if (rest) s.qd = s.qdd = 0.0;
    }
    s = AfterConstantJerk(s, jerk, period_);
    out[i] = s;
  }
  return rest || AtRest(s);
}

}  // namespace ace::control
