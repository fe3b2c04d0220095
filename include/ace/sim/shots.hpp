// The opponent's shots that open a simulated episode (paper: Methods, "Simulation", initial
// states): shot datasets in CSV files, the rules that make a shot valid from the robot's point
// of view, a synthetic dataset drawn uniformly over launch ranges, a kernel density estimate
// over each dataset, and the sampler that mixes serves and returns, synthetic and human data,
// and draws the skill state of the reward. docs/shots.md defines every rule and number.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ace/core/config.hpp"
#include "ace/core/random.hpp"
#include "ace/physics/predictor.hpp"

namespace ace::sim {

enum class ShotKind { kServe, kReturn };
const char* ToString(ShotKind kind);  // "serve", "return": the CSV spelling

// The ball just after the opponent struck it, world frame.
struct Shot {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();  // [m]
  Eigen::Vector3d v = Eigen::Vector3d::Zero();  // [m/s]
  Eigen::Vector3d w = Eigen::Vector3d::Zero();  // [rad/s]
  ShotKind kind = ShotKind::kReturn;

  physics::BallState State() const { return {p, v, w}; }
};

// ---- CSV files ---------------------------------------------------------------------------

// The header line every shot file starts with.
inline constexpr const char* kShotsCsvHeader = "px,py,pz,vx,vy,vz,wx,wy,wz,kind";

// Reads a shot file: the header, then one shot per line (kind is `serve` or `return`; blank
// lines are skipped, a trailing '\r' is ignored). Throws core::ConfigError naming the file, the
// 1-based line and the field for a missing or unreadable file, a wrong header, a wrong number of
// fields, a field that is not a finite number, or an unknown kind.
std::vector<Shot> ReadShotsCsv(const std::filesystem::path& path);

// The CSV text of `shots` (header included) with 17 significant digits, so that ReadShotsCsv
// gives back the same doubles bit for bit.
std::string ShotsCsvText(const std::vector<Shot>& shots);
// Writes ShotsCsvText(shots). Throws std::runtime_error naming the file when it cannot be written.
void WriteShotsCsv(const std::filesystem::path& path, const std::vector<Shot>& shots);

// ---- Validity ----------------------------------------------------------------------------

// Longest flight the validity check follows before it gives up waiting for a landing [s].
inline constexpr double kShotValidityHorizon = 3.0;

// Why `shot` is not a valid opening shot, or nullopt when it is. Valid: CheckStart accepts the
// start, it starts on the opponent's side (x > 0) and, within kShotValidityHorizon,
//   return: the first contact is a table contact on the robot's half (x < 0);
//   serve:  the first contact is on the server's half (x > 0), the second on the robot's half;
// so a net contact, a floor contact or a bounce on the wrong half before that makes it invalid.
std::optional<std::string> ShotInvalidReason(const Shot& shot,
                                             const physics::BallPredictor& predictor);
bool IsValidShot(const Shot& shot, const physics::BallPredictor& predictor);

// ---- Synthetic dataset -------------------------------------------------------------------

struct Interval {
  double lo = 0.0;
  double hi = 0.0;
};

// Launch states of one kind, each component uniform over its interval.
struct SyntheticShotRanges {
  ShotKind kind = ShotKind::kReturn;
  std::array<Interval, 3> p{};  // [m]
  std::array<Interval, 3> v{};  // [m/s]
  std::array<Interval, 3> w{};  // [rad/s]
};

// The ranges config/shots/synthetic.csv was generated with (docs/shots.md).
SyntheticShotRanges DefaultSyntheticShotRanges(ShotKind kind);

// Draws launch states uniformly over `ranges` (p, then v, then w, x y z each: nine Uniform draws
// per attempt) and keeps the valid ones, until `count` are kept or `max_attempts` were made, so
// the result may be shorter than `count`. Throws std::runtime_error when none was valid and
// std::invalid_argument for an interval with lo > hi or a non-finite bound.
std::vector<Shot> GenerateSyntheticShots(const SyntheticShotRanges& ranges, std::size_t count,
                                         core::Rng& rng, const physics::BallPredictor& predictor,
                                         std::size_t max_attempts);

// config/shots/synthetic.csv: kSyntheticServes serves (stream 1 of the seed) followed by
// kSyntheticReturns returns (stream 2), from the default ranges.
inline constexpr std::uint64_t kSyntheticShotsSeed = 20261213;
inline constexpr std::size_t kSyntheticServes = 150;
inline constexpr std::size_t kSyntheticReturns = 300;
std::vector<Shot> GenerateShippedSyntheticShots(const physics::BallPredictor& predictor);

// config/shots/human.csv until recorded play exists: a stand-in drawn with the statistics of
// elite play the issue gives (speeds up to 25 m/s, spins up to 150 rev/s). The distributions are
// in docs/shots.md; kHumanStandInRows valid rows, serves with probability 0.3.
inline constexpr std::uint64_t kHumanStandInSeed = 20261214;
inline constexpr std::size_t kHumanStandInRows = 200;
std::vector<Shot> GenerateHumanStandInShots(const physics::BallPredictor& predictor);

// ---- Kernel density estimate -------------------------------------------------------------

inline constexpr int kShotDimension = 9;  // p, v, w
using ShotVector = Eigen::Matrix<double, kShotDimension, 1>;
ShotVector ToVector(const Shot& shot);
Shot FromVector(const ShotVector& x, ShotKind kind);

// A Gaussian kernel density estimate over the 9-D shots of each kind of a dataset, with a
// diagonal bandwidth: h_j = bandwidth_scale * sigma_j * n^(-1/(d + 4)) (Scott's rule, d = 9,
// sigma_j the sample standard deviation of component j over the n shots of that kind, 0 for
// n = 1). A kind may be empty; sampling it is then an error.
class ShotDistribution {
 public:
  // `name` (usually the file) names the dataset in error messages. Throws std::invalid_argument
  // for a negative or non-finite bandwidth_scale.
  ShotDistribution(std::vector<Shot> shots, double bandwidth_scale, std::string name);

  // A data point of that kind picked uniformly (one Uniform draw), plus N(0, h_j^2) on each
  // component (nine Normal draws). Throws std::runtime_error naming the dataset for an empty kind.
  Shot Sample(ShotKind kind, core::Rng& rng) const;

  // Sample() until IsValidShot accepts it; throws std::runtime_error naming the dataset, the kind
  // and the last reason after `max_tries` invalid samples.
  Shot SampleValid(ShotKind kind, core::Rng& rng, const physics::BallPredictor& predictor,
                   std::size_t max_tries) const;

  std::size_t size(ShotKind kind) const { return Data(kind).size(); }
  const ShotVector& bandwidth(ShotKind kind) const { return Index(kind).bandwidth; }
  const std::vector<ShotVector>& Data(ShotKind kind) const { return Index(kind).data; }
  const std::string& name() const { return name_; }

 private:
  struct PerKind {
    std::vector<ShotVector> data;
    ShotVector bandwidth = ShotVector::Zero();
  };
  const PerKind& Index(ShotKind kind) const { return kind == ShotKind::kServe ? serve_ : ret_; }

  PerKind serve_;
  PerKind ret_;
  std::string name_;
};

// ---- Mixture and skill state -------------------------------------------------------------

// What the policy is asked to do in an episode (the reward of eq. 10): land at y_desired, with
// w_p weighting the placement term and w_s the spin term.
struct SkillState {
  double y_desired = 0.0;  // [m], over the opponent's half width
  double w_p = 0.5;        // in (0, 1)
  double w_s = 0.0;        // in (-1, 1)
};

// The largest |weight| a skill state uses: w_p in [1 - kSkillBoundary, kSkillBoundary] and w_s
// in [-kSkillBoundary, kSkillBoundary], inside the open intervals the reward requires.
inline constexpr double kSkillBoundary = 0.99;

struct SkillSamplingConfig {
  double p_zero = 0.3;      // probability that a weight is "off" (w_s = 0, w_p = 1 - boundary)
  double p_boundary = 0.3;  // probability that a weight is at a boundary, either end equally
};

// y_desired ~ U[-width/2, width/2); then for w_p and w_s in turn: u ~ U[0,1) picks "off" (u <
// p_zero), "boundary" (u < p_zero + p_boundary) or "uniform"; a second draw gives the end (below
// or above 0.5) or the uniform value. Always five Uniform draws.
SkillState SampleSkillState(const SkillSamplingConfig& config, double table_width, core::Rng& rng);

struct ShotSamplingConfig {
  double serve_fraction = 0.3;  // probability of a serve [-]
  double human_fraction = 0.5;  // probability of the human dataset [-]
  std::string synthetic_file;   // relative to the working directory
  std::string human_file;
  double bandwidth_scale = 1.0;  // times Scott's rule [-]
  std::size_t max_tries = 1000;  // KDE samples per initial state before it is an error
  SkillSamplingConfig skill;
};

// Reads the `sim.shots` section; throws core::ConfigError naming the offending key.
ShotSamplingConfig ParseShotSamplingConfig(const core::ConfigNode& shots);

// The stream initial states are drawn from, forked from core::Rng(sim.seed) like the sensor
// models' streams: `ace-tool sim shots` and `sim run` with one seed open with the same shots.
inline constexpr std::uint64_t kShotSamplingStream = 4;

struct InitialState {
  Shot shot;
  SkillState skill;
  bool human = false;  // drawn from the human dataset
};

// The initial state of an episode: kind ~ Bernoulli(serve_fraction), dataset ~
// Bernoulli(human_fraction), the skill state, then a valid KDE sample of that kind from that
// dataset. Every sample is valid by IsValidShot.
class InitialStateSampler {
 public:
  // Loads both files. Throws core::ConfigError naming the file for an unreadable file, a bad
  // row, or a kind with no valid row.
  InitialStateSampler(const ShotSamplingConfig& config, const physics::BallPredictor& predictor);
  // With datasets already built; the same checks on them (the error names each one's name()).
  InitialStateSampler(const ShotSamplingConfig& config, ShotDistribution synthetic,
                      ShotDistribution human, const physics::BallPredictor& predictor);

  InitialState Sample(core::Rng& rng) const;

  const ShotDistribution& synthetic() const { return synthetic_; }
  const ShotDistribution& human() const { return human_; }
  const ShotSamplingConfig& config() const { return config_; }

 private:
  ShotSamplingConfig config_;
  ShotDistribution synthetic_;
  ShotDistribution human_;
  physics::BallPredictor predictor_;
};

}  // namespace ace::sim
