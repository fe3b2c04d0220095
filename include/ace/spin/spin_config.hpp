// The `spin` section of the configuration: how the views' event streams are cut into CMax
// windows, what starts CMax, and the fusion's rules (docs/spin.md, "Replay and evaluation").
#pragma once

#include "ace/core/config.hpp"
#include "ace/spin/ball_centre.hpp"
#include "ace/spin/cmax.hpp"
#include "ace/spin/spin_fusion.hpp"

namespace ace::spin {

struct SpinConfig {
  double window = 0.010;  // a CMax window's length [s]
  double period = 0.005;  // one window per view every period [s]
  // CMax starts from the view's previous estimate, or else the fast estimate, if it is at most
  // this old (its window's end, or its capture) [s].
  double start_max_age = 0.1;
  // The ball's centre across the line of sight refined from the window's events (on by
  // default), or the tracker's as it is.
  bool refine_centre = true;
  BallCentreConfig centre;
  SpinFusionConfig fusion;
  CmaxConfig cmax;  // the estimator's defaults (not in the YAML)
};

// Reads the `spin` section; throws core::ConfigError naming the file, line and key.
SpinConfig ParseSpinConfig(const core::ConfigNode& spin);

}  // namespace ace::spin
