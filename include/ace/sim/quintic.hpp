// A quintic polynomial between two states (position, velocity, acceleration): the scripted
// robot's swing and the model-based striker's references.
#pragma once

namespace ace::sim {

// q(s) = sum c_k s^k for s in [0, duration], with given position, velocity and acceleration at
// both ends.
struct Quintic {
  double duration = 0.0;
  double c[6] = {};

  static Quintic Between(double q0, double v0, double a0, double q1, double v1, double a1,
                         double duration) {
    // c0..c2 from the start; c3..c5 from the end's three conditions (the classic closed form).
    const double T = duration;
    const double T2 = T * T;
    const double h = q1 - q0;
    Quintic p;
    p.duration = T;
    p.c[0] = q0;
    p.c[1] = v0;
    p.c[2] = 0.5 * a0;
    p.c[3] = (20.0 * h - (8.0 * v1 + 12.0 * v0) * T - (3.0 * a0 - a1) * T2) / (2.0 * T2 * T);
    p.c[4] =
        (-30.0 * h + (14.0 * v1 + 16.0 * v0) * T + (3.0 * a0 - 2.0 * a1) * T2) / (2.0 * T2 * T2);
    p.c[5] = (12.0 * h - 6.0 * (v1 + v0) * T + (a1 - a0) * T2) / (2.0 * T2 * T2 * T);
    return p;
  }
  // Position, velocity and acceleration at s, clamped to [0, duration].
  void At(double s, double& q, double& qd, double& qdd) const {
    s = s < 0.0 ? 0.0 : (s > duration ? duration : s);
    q = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))));
    qd = c[1] + s * (2.0 * c[2] + s * (3.0 * c[3] + s * (4.0 * c[4] + s * 5.0 * c[5])));
    qdd = 2.0 * c[2] + s * (6.0 * c[3] + s * (12.0 * c[4] + s * 20.0 * c[5]));
  }
};

}  // namespace ace::sim
