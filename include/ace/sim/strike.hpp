// A stroke found by search on the ball models: for a ball at the hitting point, the racket face
// tilted up by the preferred angle (or the nearest tilt, in 10 degree steps, that works) and
// turned so that the ball leaves it heading for an aimed point on the far half, and the racket
// speed along the face normal that lands the ball at the aimed depth (a root search on the
// predicted landing). The demo's players, the simulator's scripted robot and the model-based
// striker (policy module) strike this way.
#pragma once

#include <optional>

#include <Eigen/Core>

#include "ace/physics/predictor.hpp"
#include "ace/physics/racket_model.hpp"

namespace ace::sim {

struct StrikeTarget {
  Eigen::Vector2d landing = Eigen::Vector2d::Zero();  // aimed landing point (x, y) [m]
  double face_tilt = 0.0;                             // face normal above the horizontal [rad]
};

struct Stroke {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitX();  // racket face normal, unit
  double racket_speed = 0.0;                          // along the normal [m/s]
  physics::BallState after;                           // the ball just after the stroke
};

// A racket frame whose z axis is `normal` and whose x axis is the world's z projected on the
// face (the handle points up); `normal` must not be vertical.
Eigen::Matrix3d FaceFrameHandleUp(const Eigen::Vector3d& normal);

class StrikeSolver {
 public:
  StrikeSolver(const physics::BallPredictor& predictor, physics::RacketContactModel& racket_model);

  // Racket speeds searched [m/s], and the face tilts tried: the target's, then up to
  // kTiltSteps steps of kTiltStep to either side, nearest first.
  static constexpr double kMinSpeed = 0.0;
  static constexpr double kMaxSpeed = 30.0;
  static constexpr double kTiltStep = 0.1745329251994330;  // 10 degrees
  static constexpr int kTiltSteps = 5;
  static constexpr double kSpeedTolerance = 1e-4;  // [m/s]
  // A stroke whose landing is further than this from the target depth is none [m].
  static constexpr double kLandingCheck = 0.01;
  // The face's heading is corrected until the ball leaves it within kHeadingTolerance of the
  // aimed heading, by at most kHeadingIterations secant steps [rad].
  static constexpr double kHeadingTolerance = 1e-3;
  static constexpr int kHeadingIterations = 4;
  static constexpr double kMaxHeadingTurn = 0.5235987755982988;  // 30 degrees off the aim's
  static constexpr double kHorizon = 2.0;  // predicted flight after the stroke [s]

  // The stroke by `striker` (the half the ball is on) that lands `ball` at the target's depth
  // |x| on the other half, or nullopt when no racket speed at any of the tilts does.
  std::optional<Stroke> Solve(const physics::BallState& ball, physics::TableHalf striker,
                              const StrikeTarget& target);
  // The same by fewer flight predictions, for a policy that searches every step: from `hint`
  // when given (a stroke found for a nearby ball, the last step's) its tilt turned towards the
  // target from this ball and the speed in a bracket of kHintBracket either side of the hint's,
  // walked (doubling, up to kHintExpansions times) towards the target depth; failing that (or
  // without a hint) the tilts in Solve()'s order. The speed by regula falsi (Illinois) to
  // kDepthTolerance rather than bisection: a fifth of the predictions with a hint, a third
  // without. The stroke can differ from Solve()'s within the tolerances.
  //
  // With `scan`, a call tries at most scan->per_call tilts, from scan->next on, and leaves in
  // scan->next where the next call (the next step's, for the next estimate of the same ball)
  // goes on: no call pays for the whole scan.
  struct TiltScan {
    int next = 0;      // index into the tilts in Solve()'s order
    int per_call = 1;  // tilts tried per call after the hint
  };
  std::optional<Stroke> SolveQuickly(const physics::BallState& ball, physics::TableHalf striker,
                                     const StrikeTarget& target, const Stroke* hint,
                                     TiltScan* scan = nullptr);
  static constexpr double kShort = -10.0;
  static constexpr double kLong = 10.0;
  static constexpr double kLandingBound = 5.0;  // beyond any landing's error on a 2.74 m table
  // A bracket this narrow [m/s] with no landing at its ends closes on a jump: SolveQuickly()
  // gives that tilt up (Solve() goes on to kSpeedTolerance).
  static constexpr double kJumpWidth = 0.01;
  // Whether the last SolveQuickly() found its stroke from the hint.
  bool used_hint() const { return used_hint_; }
  static constexpr double kHintBracket = 0.25;  // [m/s] either side
  static constexpr int kHintExpansions = 4;
  static constexpr double kDepthTolerance = 1e-4;  // [m]

 private:
  // The face searched: tilted up by `tilt`, turned so that the ball heads along `aim` (the
  // heading from the ball to the aimed point). `heading` is the normal's heading last found for
  // that (the aim to begin with): each speed's correction starts from it. Headings in [rad].
  struct Face {
    double aim = 0.0;
    double tilt = 0.0;
    double heading = 0.0;
  };
  static Face FaceFor(const physics::BallState& ball, const StrikeTarget& target, double tilt);
  std::optional<Stroke> SolveAtTilt(const physics::BallState& ball, physics::TableHalf striker,
                                    const StrikeTarget& target, double tilt,
                                    bool regula_falsi = false);
  std::optional<Stroke> SolveNear(const physics::BallState& ball, physics::TableHalf striker,
                                  const StrikeTarget& target, const Stroke& hint);
  // Closes the bracket [lo, hi] (short at lo, long at hi) by regula falsi; nullopt when it
  // closes on a jump rather than a landing within kLandingCheck.
  std::optional<Stroke> Close(const physics::BallState& ball, physics::TableHalf striker, Face face,
                              double depth, double lo, double hi, double f_lo, double f_hi);
  // The normal of `face` at racket speed `speed`, its heading corrected so that the ball leaves
  // heading along face.aim (the rubber's grip and the spin turn it off the normal's heading);
  // the contact's outcome in `hit`.
  Eigen::Vector3d AimedNormal(const physics::BallState& ball, Face& face, double speed,
                              physics::ContactOutcome& hit);
  // Landing depth error for a racket speed [m]: |x| - depth for a landing on the far half
  // (within +-kLandingBound), kShort for the net or the own half, kLong for no landing there.
  // `stroke`, when given, gets the stroke (normal, speed, the ball after it).
  double LandingError(const physics::BallState& ball, physics::TableHalf striker, Face& face,
                      double speed, double depth, Stroke* stroke);

  const physics::BallPredictor& predictor_;
  physics::RacketContactModel& racket_model_;
  bool used_hint_ = false;
};

}  // namespace ace::sim
