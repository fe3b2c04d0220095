// Statistics of a simulator log: measurements matched to the truth at their capture times.
#include "ace/app/sim_stats.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <unordered_map>
#include <vector>

#include <BallPositionMeasurement.h>
#include <SpinMeasurement.h>
#include <TruthBall.h>
#include <TruthEvent.h>
#include <Eigen/Geometry>

#include "ace/app/ball_log.hpp"
#include "ace/app/sim_log.hpp"
#include "ace/io/mcap_reader.hpp"
#include "ace/msgs/cdr.hpp"

namespace ace::app {
namespace {

Eigen::Vector3d ToVector(const std::array<double, 3>& a) {
  return {a[0], a[1], a[2]};
}

// Welford's running mean and variance, with the extremes.
class Accumulator {
 public:
  void Add(double x) {
    ++n_;
    const double delta = x - mean_;
    mean_ += delta / static_cast<double>(n_);
    m2_ += delta * (x - mean_);
    min_ = std::min(min_, x);
    max_ = std::max(max_, x);
  }
  SampleStats Stats() const {
    SampleStats s;
    s.n = n_;
    if (n_ == 0) return s;
    s.mean = mean_;
    s.std = n_ > 1 ? std::sqrt(m2_ / static_cast<double>(n_ - 1)) : 0.0;
    s.min = min_;
    s.max = max_;
    return s;
  }

 private:
  std::size_t n_ = 0;
  double mean_ = 0.0;
  double m2_ = 0.0;
  double min_ = std::numeric_limits<double>::infinity();
  double max_ = -std::numeric_limits<double>::infinity();
};

// The spin errors of one stretch between contact events.
struct Stretch {
  std::vector<double> magnitude_errors;  // |w_measured| - |w_true|
  std::vector<Eigen::Vector3d> axes;     // measured unit axes
  Eigen::Vector3d true_axis = Eigen::Vector3d::Zero();
};

struct EpisodeTruth {
  std::unordered_map<std::int64_t, msgs::TruthBall> ball;  // by stamp
  std::vector<std::int64_t> contacts;                      // contact stamps, in order
  std::int64_t racket_contact = std::numeric_limits<std::int64_t>::max();
};

template <class Message>
bool Decode(const io::McapMessage& m, Message& out) {
  return msgs::DecodeCdr(m.data, out);
}

}  // namespace

SimLogStats ComputeSimLogStats(const std::filesystem::path& path) {
  io::McapReader reader(path);
  SimLogStats stats;
  const io::McapMetadata* recorded = nullptr;
  for (const io::McapMetadata& m : reader.metadata()) {
    if (m.name == kConfigMetadataName && m.values.count("yaml")) recorded = &m;
  }
  if (recorded == nullptr) {
    throw std::runtime_error(path.string() + ": no recorded configuration (metadata '" +
                             std::string(kConfigMetadataName) + "'): not a simulator log");
  }
  bool simulator_log = false;
  for (const auto& [id, channel] : reader.channels())
    simulator_log = simulator_log || channel.topic == kTruthBallTopic;
  if (!simulator_log) {
    throw std::runtime_error(path.string() + ": no " + std::string(kTruthBallTopic) +
                             " channel: not a simulator log");
  }

  stats.config = ParseAceConfig(core::ConfigDocument::FromText(
      recorded->values.at("yaml"),
      path.string() + " (metadata " + std::string(kConfigMetadataName) + ")"));
  const sim::SensorModelsConfig& sensors = stats.config.sim;
  const double command_period_ns = stats.config.joint_dynamics.command_period * 1e9;
  const auto grid_index = [&](std::int64_t stamp) {
    return std::llround(static_cast<double>(stamp) / command_period_ns);
  };
  const double command_period = stats.config.joint_dynamics.command_period;
  const std::int64_t position_every = sim::CommandPeriodsIn(
      sensors.ball_position.period, command_period, "sim.sensors.ball_position.period");
  const std::int64_t spin_every =
      sim::CommandPeriodsIn(sensors.spin.period, command_period, "sim.sensors.spin.period");
  const auto blackout_ns =
      static_cast<std::int64_t>(std::llround(sensors.spin.contact_blackout * 1e9));

  std::map<std::uint32_t, EpisodeTruth> truth;  // the episodes measurements may still refer to
  std::map<std::pair<std::uint32_t, std::size_t>, Stretch> stretches;
  Accumulator reward, position_latency, spin_latency, position_error[3];
  const double min_spin = 5.0 * sensors.spin.magnitude_noise_std + 1.0;

  reader.ReadMessages([&](const io::McapMessage& m) {
    const std::string& topic = m.channel->topic;
    if (topic == kTruthBallTopic) {
      msgs::TruthBall b;
      if (!Decode(m, b)) return;
      EpisodeTruth& episode = truth[b.episode()];
      episode.ball[b.stamp_ns()] = b;
      const std::int64_t k = grid_index(b.stamp_ns());
      if (k % position_every == 0) ++stats.position_dropout.expected;
      if (k % spin_every == 0) {
        const bool blackout = b.stamp_ns() >= episode.racket_contact &&
                              b.stamp_ns() < episode.racket_contact + blackout_ns;
        ++(blackout ? stats.spin_dropout_blackout : stats.spin_dropout).expected;
      }
    } else if (topic == kTruthEventsTopic) {
      msgs::TruthEvent e;
      if (!Decode(m, e)) return;
      if (e.kind() == msgs::EVENT_EPISODE_START) {
        // Measurements arrive within the gap between episodes: two episodes are enough.
        while (!truth.empty() && truth.begin()->first + 1 < e.episode())
          truth.erase(truth.begin());
        truth[e.episode()];
      } else if (e.kind() == msgs::EVENT_CONTACT) {
        ++stats.contacts;
        EpisodeTruth& episode = truth[e.episode()];
        episode.contacts.push_back(e.stamp_ns());
        if (e.surface() == "racket")
          episode.racket_contact = std::min(episode.racket_contact, e.stamp_ns());
      } else {
        ++stats.episodes;
        ++stats.outcomes[e.outcome()];
        ++stats.ends[e.end_reason()];
        reward.Add(e.reward());
      }
    } else if (topic == kBallPositionTopic) {
      msgs::BallPositionMeasurement p;
      if (!Decode(m, p)) return;
      const auto episode = truth.find(p.episode());
      const auto at = episode == truth.end() ? decltype(episode->second.ball.end())()
                                             : episode->second.ball.find(p.capture_ns());
      if (episode == truth.end() || at == episode->second.ball.end()) {
        ++stats.unmatched;
        return;
      }
      ++stats.position_dropout.received;
      position_latency.Add(static_cast<double>(p.arrival_ns() - p.capture_ns()) * 1e-9);
      for (int i = 0; i < 3; ++i)
        position_error[i].Add(p.p()[static_cast<std::size_t>(i)] -
                              at->second.p()[static_cast<std::size_t>(i)]);
    } else if (topic == kSpinTopic) {
      msgs::SpinMeasurement s;
      if (!Decode(m, s)) return;
      const auto episode = truth.find(s.episode());
      if (episode == truth.end()) {
        ++stats.unmatched;
        return;
      }
      const EpisodeTruth& e = episode->second;
      const auto at = e.ball.find(s.capture_ns());
      if (at == e.ball.end()) {
        ++stats.unmatched;
        return;
      }
      const bool blackout =
          s.capture_ns() >= e.racket_contact && s.capture_ns() < e.racket_contact + blackout_ns;
      ++(blackout ? stats.spin_dropout_blackout : stats.spin_dropout).received;
      spin_latency.Add(static_cast<double>(s.arrival_ns() - s.capture_ns()) * 1e-9);
      const Eigen::Vector3d w_true = ToVector(at->second.w());
      const Eigen::Vector3d w = ToVector(s.w());
      if (w_true.norm() < min_spin) return;  // the magnitude may clamp at 0, the axis is loose
      const auto contacts_before = static_cast<std::size_t>(
          std::upper_bound(e.contacts.begin(), e.contacts.end(), s.capture_ns()) -
          e.contacts.begin());
      Stretch& stretch = stretches[{s.episode(), contacts_before}];
      stretch.magnitude_errors.push_back(w.norm() - w_true.norm());
      stretch.axes.push_back(w.normalized());
      stretch.true_axis = w_true.normalized();
      ++stats.spin_error.samples;
    }
  });

  stats.reward_mean = reward.Stats().mean;
  stats.position_latency = position_latency.Stats();
  stats.spin_latency = spin_latency.Stats();
  for (int i = 0; i < 3; ++i)
    stats.position_error[i] = position_error[i].Stats();

  // Noise: pooled within-stretch variance. Bias: variance of the stretch means about the truth
  // less the noise variance each mean still carries (noise^2 / n).
  double magnitude_within = 0.0, axis_within = 0.0, magnitude_between = 0.0, axis_between = 0.0;
  double dof = 0.0;
  std::size_t used = 0;
  std::vector<std::pair<double, double>> means;  // (magnitude mean, axis angle), with n
  std::vector<std::size_t> counts;
  for (const auto& [key, stretch] : stretches) {
    const std::size_t n = stretch.axes.size();
    if (n < 2) continue;
    ++used;
    double mean = 0.0;
    Eigen::Vector3d axis_mean = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < n; ++i) {
      mean += stretch.magnitude_errors[i];
      axis_mean += stretch.axes[i];
    }
    mean /= static_cast<double>(n);
    axis_mean.normalize();
    for (std::size_t i = 0; i < n; ++i) {
      const double d = stretch.magnitude_errors[i] - mean;
      magnitude_within += d * d;
      const double angle =
          std::atan2(stretch.axes[i].cross(axis_mean).norm(), stretch.axes[i].dot(axis_mean));
      axis_within += angle * angle;
    }
    dof += static_cast<double>(n - 1);
    const double bias_angle =
        std::atan2(axis_mean.cross(stretch.true_axis).norm(), axis_mean.dot(stretch.true_axis));
    means.emplace_back(mean, bias_angle);
    counts.push_back(n);
  }
  SpinErrorStats& spin = stats.spin_error;
  spin.stretches = used;
  if (used > 0 && dof > 0.0) {
    const double magnitude_noise2 = magnitude_within / dof;
    // The axis deviations are two-dimensional: n - 1 of them per stretch are free, each with
    // E|d|^2 = sigma^2 (the mean removes one of n).
    const double axis_noise2 = axis_within / dof;
    for (std::size_t i = 0; i < means.size(); ++i) {
      const double n = static_cast<double>(counts[i]);
      magnitude_between += means[i].first * means[i].first - magnitude_noise2 / n;
      axis_between += means[i].second * means[i].second - axis_noise2 / n;
    }
    spin.magnitude_noise = std::sqrt(magnitude_noise2);
    spin.axis_noise = std::sqrt(axis_noise2);
    spin.magnitude_bias = std::sqrt(std::max(0.0, magnitude_between / static_cast<double>(used)));
    spin.axis_bias = std::sqrt(std::max(0.0, axis_between / static_cast<double>(used)));
  }
  return stats;
}

}  // namespace ace::app
