// The simulator's MCAP log (`ace-tool sim run`): ground truth on /truth/ball, /truth/robot and
// /truth/events, measurements on /sensors/ball_position and /sensors/spin, optionally the
// cameras' mask datagrams on /camera/<id>/mask and the GCS units' events and commands on
// /gcs/<k>/events and /gcs/<k>/state, and the resolved configuration as metadata. Topics and
// fields are listed in docs/logs.md.
#pragma once

#include <TruthBall.h>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ace/io/mcap_writer.hpp"
#include "ace/sim/camera_masks.hpp"
#include "ace/sim/episode.hpp"
#include "ace/sim/gcs_event_cameras.hpp"
#include "ace/sim/rig_masks.hpp"
#include "ace/spin/evt3.hpp"

namespace ace::app {

inline constexpr std::string_view kTruthBallTopic = "/truth/ball";
inline constexpr std::string_view kTruthRobotTopic = "/truth/robot";
inline constexpr std::string_view kTruthEventsTopic = "/truth/events";
inline constexpr std::string_view kBallPositionTopic = "/sensors/ball_position";
inline constexpr std::string_view kSpinTopic = "/sensors/spin";
// `/camera/<id>/mask`: one camera's mask datagrams, raw (docs/protocols.md), without a schema.
inline constexpr std::string_view kCameraMaskEncoding = "ace.mask.v1";
std::string CameraMaskTopic(int camera_id);
// `/gcs/<k>/events`: GCS unit k's event camera, EVT 3.0 words (docs/protocols.md), without a
// schema; the messages of one topic are one stream (decode them in order, as one).
inline constexpr std::string_view kGcsEventsEncoding = "ace.evt3";
std::string GcsEventsTopic(std::size_t unit);
// `/gcs/<k>/state`: ace::msgs::GazeState at each of unit k's commands.
std::string GcsStateTopic(std::size_t unit);

// `/truth/ball`'s message: the true ball at `stamp_ns`.
msgs::TruthBall ToTruthBallMessage(std::int64_t stamp_ns, std::uint32_t episode, bool in_flight,
                                   const physics::BallState& ball);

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

  // From now on, renders every camera's mask at each trigger (a truth time on the cameras'
  // period grid) and records its datagrams on CameraMaskTopic(id): log time the arrival
  // (exposure + latency), publish time the exposure. What hides the ball: the robot's links as
  // its collision geometry (robot.urdf, robot.collision) at the truth's joint positions, the
  // racket's blade as its disc (robot.racket; the geometry's box around it would hide too
  // much), the table and the net. Throws core::ConfigError for a period that is not a multiple
  // of the command period or unreadable robot files.
  void EnableCameraMasks(std::vector<perception::CameraModel> rig,
                         const sim::CameraMasksConfig& config, double command_period,
                         double ball_radius, const sim::WorldRobotConfig& robot,
                         std::uint64_t seed);

  // From now on, runs the GCS units on the measurements this log records (`cameras`, started
  // at the next truth) and records each unit's events, one message per simulation step (log
  // time its end, publish time its start), and its commands.
  void EnableGcsEvents(std::unique_ptr<sim::GcsEventCameras> cameras);

  // Events recorded so far, of every unit.
  std::uint64_t gcs_events() const { return gcs_ ? gcs_->events : 0; }

  void Close() {
    FlushMasks(std::nullopt);
    writer_.Close();
  }

 private:
  io::McapWriter writer_;
  std::uint16_t ball_channel_ = 0;
  std::uint16_t robot_channel_ = 0;
  std::uint16_t events_channel_ = 0;
  std::uint16_t position_channel_ = 0;
  std::uint16_t spin_channel_ = 0;
  std::vector<std::byte> buffer_;  // reused for every message

  struct CameraMasks {
    std::unique_ptr<sim::RigMasks> rig;
    std::vector<std::uint16_t> channels;  // per camera
  };
  std::optional<CameraMasks> masks_;

  struct GcsEvents {
    std::unique_ptr<sim::GcsEventCameras> cameras;
    std::vector<spin::Evt3Encoder> encoders;
    std::vector<std::uint16_t> event_channels;
    std::vector<std::uint16_t> state_channels;
    std::vector<sim::GcsUnitStep> steps;
    std::vector<std::uint8_t> words;
    double t = 0.0;  // of the last step
    std::uint64_t events = 0;
  };
  std::optional<GcsEvents> gcs_;
  void RecordGcs(double t, const physics::BallState& ball);
  void RecordMasks(double t, const physics::BallState& ball, const sim::RobotState& robot);
  // Writes the pending datagrams that arrived by `log_time` (all of them without it).
  void FlushMasks(std::optional<std::uint64_t> log_time);
};

}  // namespace ace::app
