#include "ace/spin/spin_config.hpp"

#include <cmath>

namespace ace::spin {

SpinConfig ParseSpinConfig(const core::ConfigNode& spin) {
  using core::NumberRange;
  SpinConfig c;
  // Under a millisecond a window would hold too few events (and a period that rounds to 0 ns
  // would never advance).
  c.window = spin.Number("window", NumberRange::Closed(0.001, 0.1), "s");
  c.period = spin.Number("period", NumberRange::Closed(0.001, 1.0), "s");
  c.start_max_age = spin.Number("start_max_age", NumberRange::Positive(10.0), "s");
  const core::ConfigNode centre = spin.Child("centre");
  c.refine_centre = centre.Bool("refine");
  c.centre.limb_sigma_px = centre.Number("limb_sigma", NumberRange::Positive(100.0), "px");
  c.centre.outlier_distance = centre.Number("outlier_distance", NumberRange::Positive(0.1), "m");
  centre.ExpectNoOtherKeys();
  const core::ConfigNode fusion = spin.Child("fusion");
  c.fusion.max_age_ns =
      std::llround(fusion.Number("max_age", NumberRange::Positive(10.0), "s") * 1e9);
  c.fusion.cmax_max_sigma = fusion.Number("cmax_max_sigma", NumberRange::Positive(1e4), "rad/s");
  fusion.ExpectNoOtherKeys();
  spin.ExpectNoOtherKeys();
  return c;
}

}  // namespace ace::spin
