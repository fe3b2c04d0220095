// What the control tests share: the default robot's joint limits, read from the shipped
// config/default.yaml, and random states of a joint's safe set S.
#pragma once

#include <string>

#include "ace/control/action_mapper.hpp"
#include "ace/control/reset_trajectory.hpp"
#include "ace/core/config.hpp"
#include "ace/core/random.hpp"
#include "ace/robot/joint_limits.hpp"

namespace ace::test {

inline const robot::JointLimits& DefaultLimits() {
  static const robot::JointLimits limits = robot::ParseJointLimits(
      core::ConfigDocument::FromFile(std::string(ACE_SOURCE_DIR) + "/config/default.yaml")
          .Root()
          .Child("robot")
          .Child("limits"));
  return limits;
}

// A random state of S: rejection sampling over the box |qd| <= v, |qdd| <= a, and with
// `on_boundary` pushed onto S's boundary by bisection along the ray from the rest state at
// mid-range through it.
inline control::JointSample RandomSafeState(const control::JointActionMapper& mapper,
                                            core::Rng& rng, bool on_boundary) {
  const robot::JointLimit& l = mapper.limits();
  for (;;) {
    const control::JointSample x{rng.Uniform(l.position_min, l.position_max),
                                 rng.Uniform(-l.velocity, l.velocity),
                                 rng.Uniform(-l.acceleration, l.acceleration)};
    if (!mapper.InSafeSet(x)) continue;
    if (!on_boundary) return x;
    const double centre = 0.5 * (l.position_min + l.position_max);
    const auto at = [&](double s) {
      return control::JointSample{centre + s * (x.q - centre), s * x.qd, s * x.qdd};
    };
    double inside = 1.0;
    double outside = 2.0;
    while (mapper.InSafeSet(at(outside)))
      outside *= 2.0;
    for (int i = 0; i < 60; ++i) {
      const double mid = 0.5 * (inside + outside);
      (mapper.InSafeSet(at(mid)) ? inside : outside) = mid;
    }
    return at(inside);
  }
}

// Where a reset's pieces end, integrated here from its start (At() and Sample() hold the goal
// after the last piece whatever the pieces do).
inline control::JointSample End(const control::JointReset& reset) {
  control::JointSample s = reset.start();
  for (const auto& piece : reset.pieces())
    s = control::AfterConstantJerk(s, piece.jerk, piece.duration);
  return s;
}

}  // namespace ace::test
