#include "ace/app/sim_court.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <system_error>

#include "ace/core/random.hpp"
#include "ace/perception/camera_model.hpp"
#include "ace/sim/shots.hpp"

namespace ace::app {
namespace {

// The court starts this long after it is built (the perception's sockets are bound by then).
constexpr std::int64_t kStartDelayNs = 100'000'000;

}  // namespace

SimCourt::SimCourt(const AceConfig& config, const std::vector<std::uint16_t>& ports,
                   core::Clock& clock)
    : config_(&config),
      clock_(&clock),
      origin_ns_(clock.NowNs() + kStartDelayNs),
      simulator_(std::make_unique<sim::Simulator>(config.physics, config.joint_dynamics,
                                                  config.joint_limits, config.sim, config.world)),
      ports_(ports) {
  std::vector<perception::CameraModel> rig;
  for (const auto& c : perception::ReadRigCalibrations(config.cameras.calibration))
    rig.emplace_back(c);
  rig_ = std::make_unique<sim::RigMasks>(
      std::move(rig), config.cameras, config.joint_dynamics.command_period,
      config.physics.ball.radius, config.world.robot, config.sim.seed, origin_ns_);
  socket_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (socket_ < 0) throw std::system_error(errno, std::generic_category(), "sim court: socket");
}

SimCourt::~SimCourt() {
  if (socket_ >= 0) ::close(socket_);
}

void SimCourt::Run(std::function<bool()> stop, std::function<void(std::int64_t)> beat) {
  stop_ = std::move(stop);
  beat_ = std::move(beat);
  const sim::InitialStateSampler sampler(config_->shots, simulator_->world().predictor());
  sim::HoldController hold(simulator_->world());
  core::Rng rng = core::Rng(config_->sim.seed).Fork(sim::kShotSamplingStream);
  while (!stop_()) {
    simulator_->RunEpisode(sampler.Sample(rng), hold, this);
    if (!stop_()) ++counts_.episodes;  // (the one run out after a stop does not count)
  }
  rig_->DropPending();
  stop_ = {};
  beat_ = {};
}

void SimCourt::OnTruth(std::uint32_t episode, double t, const physics::BallState& ball,
                       bool in_flight, const sim::RobotState& robot) {
  if (!stop_ || stop_()) return;
  const std::int64_t step_ns = origin_ns_ + std::llround(t * 1e9);
  WaitUntil(step_ns);
  if (truth_sink_) truth_sink_({step_ns, episode, in_flight, ball});
  rig_->Render(t, ball, robot);
  rig_->TakeArrived(step_ns, [this](const sim::RigDatagram& d) { Send(d); });
}

void SimCourt::WaitUntil(std::int64_t until_ns) {
  constexpr std::int64_t kBeatEveryNs = 20'000'000;
  for (;;) {
    const std::int64_t now = clock_->NowNs();
    beat_(now);
    rig_->TakeArrived(std::min(now, until_ns), [this](const sim::RigDatagram& d) { Send(d); });
    if (now >= until_ns) return;
    std::int64_t wake = std::min(until_ns, now + kBeatEveryNs);
    // (the datagrams of an episode's last frames fall due in the pause after it)
    if (const auto next = rig_->next_arrival()) wake = std::min(wake, std::max(now, *next));
    clock_->SleepUntil(wake);
  }
}

void SimCourt::Send(const sim::RigDatagram& d) {
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(ports_[d.camera % ports_.size()]);
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::sendto(socket_, d.bytes.data(), d.bytes.size(), 0, reinterpret_cast<const sockaddr*>(&to),
               sizeof(to)) == static_cast<ssize_t>(d.bytes.size())) {
    ++counts_.datagrams;
  } else {
    ++counts_.send_failed;
  }
}

}  // namespace ace::app
