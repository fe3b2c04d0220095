// What a simulator log says about its episodes and its sensors (`ace-tool sim stats`): outcome
// counts, and the noise, latency and dropout of the recorded measurements measured against the
// recorded truth, next to the configuration recorded in the same log. The estimators are in
// docs/simulation.md, "Statistics of a log".
#pragma once

#include <cstddef>
#include <filesystem>
#include <map>
#include <string>

#include "ace/app/config.hpp"

namespace ace::app {

// Mean and standard deviation (n - 1) of a sample, with its extremes.
struct SampleStats {
  std::size_t n = 0;
  double mean = 0.0;
  double std = 0.0;
  double min = 0.0;
  double max = 0.0;
};

struct DropoutStats {
  std::size_t expected = 0;  // capture instants on the sensor's grid while an episode ran
  std::size_t received = 0;  // measurements in the log
  double rate() const {
    return expected == 0 ? 0.0
                         : 1.0 - static_cast<double>(received) / static_cast<double>(expected);
  }
};

// Precision and accuracy of the spin estimates, separated over the stretches between contact
// events (the bias is constant within one): the pooled within-stretch spread estimates the
// noise, the spread of the stretch means (less the noise's share) the bias.
struct SpinErrorStats {
  std::size_t samples = 0;
  std::size_t stretches = 0;     // with at least two samples
  double magnitude_noise = 0.0;  // [rad/s]
  double magnitude_bias = 0.0;   // [rad/s]
  double axis_noise = 0.0;       // [rad]
  double axis_bias = 0.0;        // [rad]
};

struct SimLogStats {
  AceConfig config;  // as recorded in the log's metadata
  std::size_t episodes = 0;
  std::map<std::string, std::size_t> outcomes;  // by sim::ToString(Outcome)
  std::map<std::string, std::size_t> ends;      // by sim::ToString(EpisodeEnd)
  double reward_mean = 0.0;
  std::size_t contacts = 0;

  DropoutStats position_dropout;
  SampleStats position_latency;        // arrival - capture [s]
  SampleStats position_error[3];       // measured - true, per axis [m]
  DropoutStats spin_dropout;           // outside the racket-contact blackout
  DropoutStats spin_dropout_blackout;  // within it
  SampleStats spin_latency;            // [s]
  SpinErrorStats spin_error;
  std::size_t unmatched = 0;  // measurements without a truth sample at their capture time
};

// Reads the log; throws std::runtime_error naming the file when it is not a simulator log (no
// recorded configuration, or none of the simulator's topics) and core::ConfigError when its
// recorded configuration does not parse.
SimLogStats ComputeSimLogStats(const std::filesystem::path& path);

}  // namespace ace::app
