// The simulator's MCAP log (`ace-tool sim run`): ground truth on /truth/ball, /truth/robot and
// /truth/events, measurements on /sensors/ball_position and /sensors/spin, and the resolved
// configuration as metadata. Topics and fields are listed in docs/logs.md.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string_view>
#include <vector>

#include "ace/io/mcap_writer.hpp"
#include "ace/sim/episode.hpp"

namespace ace::app {

inline constexpr std::string_view kTruthBallTopic = "/truth/ball";
inline constexpr std::string_view kTruthRobotTopic = "/truth/robot";
inline constexpr std::string_view kTruthEventsTopic = "/truth/events";
inline constexpr std::string_view kBallPositionTopic = "/sensors/ball_position";
inline constexpr std::string_view kSpinTopic = "/sensors/spin";

// Records everything the simulator reports. Truth and events are logged at their time, the
// measurements at their arrival time (publish time: capture time).
class SimLogWriter : public sim::EpisodeObserver {
 public:
  // Creates the file (throws naming it) and records `config_yaml` as metadata.
  SimLogWriter(const std::filesystem::path& path, const io::McapWriterOptions& options,
               std::string_view config_yaml);

  void OnEpisodeStart(std::uint32_t episode, double t, const sim::InitialState& initial) override;
  void OnTruth(std::uint32_t episode, double t, const physics::BallState& ball, bool in_flight,
               const sim::RobotState& robot) override;
  void OnContact(std::uint32_t episode, const physics::ContactEvent& contact) override;
  void OnEpisodeEnd(const sim::EpisodeResult& result) override;
  void OnBallPosition(std::uint32_t episode, const sim::BallPositionMeasurement& m) override;
  void OnSpin(std::uint32_t episode, const sim::SpinMeasurement& m) override;

  void Close() { writer_.Close(); }

 private:
  io::McapWriter writer_;
  std::uint16_t ball_channel_ = 0;
  std::uint16_t robot_channel_ = 0;
  std::uint16_t events_channel_ = 0;
  std::uint16_t position_channel_ = 0;
  std::uint16_t spin_channel_ = 0;
  std::vector<std::byte> buffer_;  // reused for every message
};

}  // namespace ace::app
