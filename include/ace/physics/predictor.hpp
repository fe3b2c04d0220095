// Ball trajectory prediction on the court: flight integrated with RK4 at a fixed step, contacts
// with the table, the net and the floor located in continuous time, and the queries the
// tracker, the simulator and the policy need (state at a time, crossing of a plane x = x_p,
// landing point on either half of the table).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "ace/physics/ball_state.hpp"
#include "ace/physics/contact.hpp"
#include "ace/physics/flight.hpp"
#include "ace/physics/params.hpp"

namespace ace::physics {

enum class ContactSurface { kTable, kNet, kFloor, kRacket };
const char* ToString(ContactSurface surface);

struct ContactEvent {
  double t = 0.0;  // [s]
  ContactSurface surface = ContactSurface::kTable;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();     // ball centre at contact [m]
  Eigen::Vector3d v_in = Eigen::Vector3d::Zero();  // before [m/s]
  Eigen::Vector3d w_in = Eigen::Vector3d::Zero();  // before [rad/s]
  Eigen::Vector3d v = Eigen::Vector3d::Zero();     // after [m/s]
  Eigen::Vector3d w = Eigen::Vector3d::Zero();     // after [rad/s]
};

// Why a prediction stopped.
enum class TrajectoryEnd {
  kTimeLimit,     // reached the requested end time
  kNet,           // touched the net (the model does not continue through a net contact)
  kFloor,         // reached the floor
  kRolling,       // met the table slower than table.min_bounce_speed: it no longer bounces
  kContactLimit,  // kMaxContacts contacts in one prediction (degenerate parameters)
  kDiverged,      // the integration left the models' range (not finite, or over 2 kMaxBallSpeed)
};
const char* ToString(TrajectoryEnd end);

struct TrajectorySample {
  double t = 0.0;
  BallState state;
};

struct Trajectory {
  double sample_dt = 0.0;
  std::vector<TrajectorySample> samples;  // at t0 + i * sample_dt
  std::vector<ContactEvent> events;       // in time order
  TrajectoryEnd end = TrajectoryEnd::kTimeLimit;
  TrajectorySample last;  // state where the prediction stopped

  void Clear() {
    samples.clear();
    events.clear();
    end = TrajectoryEnd::kTimeLimit;
  }
};

// Calls on_sample(const TrajectorySample&) and on_event(const ContactEvent&) for the samples
// and contacts of `trajectory` before time `until`, merged in time order (a contact before a
// sample at the same time).
template <class OnSample, class OnEvent>
void VisitInTimeOrder(const Trajectory& trajectory, double until, OnSample&& on_sample,
                      OnEvent&& on_event) {
  const auto& events = trajectory.events;
  std::size_t e = 0;
  for (const TrajectorySample& sample : trajectory.samples) {
    if (sample.t >= until) break;
    while (e < events.size() && events[e].t <= sample.t)
      on_event(events[e++]);
    on_sample(sample);
  }
  while (e < events.size() && events[e].t < until)
    on_event(events[e++]);
}

enum class TableHalf { kRobot, kOpponent };  // x < 0 and x > 0

// Input sanity limits of the models [m/s], [rad/s].
inline constexpr double kMaxBallSpeed = 60.0;
inline constexpr double kMaxBallSpin = 1500.0;
// Contacts one prediction may record before it stops (kContactLimit).
inline constexpr std::size_t kMaxContacts = 100000;

class BallPredictor {
 public:
  explicit BallPredictor(const PhysicsParams& params);

  // Why `state` is not a valid start (not finite, too fast, spinning too fast, inside or under
  // the table, in the net, under the floor), or nullopt when it is.
  std::optional<std::string> CheckStart(const BallState& state) const;

  // Predicts from `start` at time t0 up to t_end: samples at t0 + i sample_dt <= t_end, every
  // contact up to t_end, and `last`, the state at t_end or where a terminal contact stopped it.
  // sample_dt must be positive and finite (otherwise only the start is recorded). Reuses
  // `out`'s capacity: no allocation once it has grown.
  void Predict(const BallState& start, double t0, double t_end, double sample_dt,
               Trajectory& out) const;

  // Advances `state` at time `t` to `t_to` through contacts, appending them to `events` when
  // given. Returns kTimeLimit when t_to was reached; otherwise `t` is the terminal contact time.
  TrajectoryEnd Advance(BallState& state, double& t, double t_to,
                        std::vector<ContactEvent>* events) const;

  // As Advance, but stops after the first contact: `contact` holds it, `t` is its time and
  // `state` the state just after it (so that the caller can act on the contact, e.g. perturb
  // a bounce, before the flight goes on). Without a contact before t_to, `contact` is empty and
  // the result is Advance's. After a contact the result is kTimeLimit unless the contact ends
  // the trajectory (kNet, kFloor, kRolling).
  TrajectoryEnd AdvanceToContact(BallState& state, double& t, double t_to,
                                 std::optional<ContactEvent>& contact) const;

  // The state at time t of a predicted trajectory, nullopt outside its time span.
  std::optional<BallState> StateAt(const Trajectory& trajectory, double t) const;

  // The first time the ball centre reaches the plane x = x_plane, with the state then.
  std::optional<TrajectorySample> FirstCrossingX(const Trajectory& trajectory,
                                                 double x_plane) const;

  // The first table contact on that half.
  std::optional<ContactEvent> Landing(const Trajectory& trajectory, TableHalf half) const;

  const PhysicsParams& params() const { return params_; }
  const FlightModel& flight() const { return flight_; }

 private:
  // What a gap is measured to: the net is its plane (the ball's surface reaching x = 0 from the
  // side it is on) and its top edge (the cord, for a ball dropping onto it).
  enum class Surface { kTable, kNetPlane, kNetTop, kFloor };
  // Signed distance from the ball's surface to `surface`; `net_side` is the sign of x at the
  // start of the step.
  double Gap(Surface surface, const BallState& s, double net_side) const;
  bool IsContact(Surface surface, const BallState& s) const;
  bool WithinNetSpan(const BallState& s) const;
  TrajectoryEnd AdvanceImpl(BallState& state, double& t, double t_to,
                            std::vector<ContactEvent>* events,
                            std::optional<ContactEvent>* first_contact) const;
  // Earliest tau in (0, h] at which the gap to `surface` closes, by bisection.
  double LocateContact(Surface surface, const BallState& s, double h, double net_side) const;

  PhysicsParams params_;
  FlightModel flight_;
};

}  // namespace ace::physics
