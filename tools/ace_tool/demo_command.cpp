// A predicted rally. Each player strikes where the ball crosses |x| = plane_x after bouncing on
// their half with sim::StrikeSolver: the racket face tilted up by face_tilt_deg and turned
// towards an aimed point on the other half, the racket speed along the face normal found by
// bisection on the predicted landing depth. A demonstration of the models, not the striker.
#include "demo_command.hpp"

#include <cmath>
#include <cstdio>
#include <iostream>
#include <numbers>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "ace/app/ball_log.hpp"
#include "ace/io/mcap_reader.hpp"
#include "ace/physics/contact.hpp"
#include "ace/physics/predictor.hpp"
#include "ace/physics/racket_model.hpp"
#include "ace/sim/strike.hpp"

namespace ace::tool {
namespace {

using physics::BallPredictor;
using physics::BallState;
using physics::TableHalf;
using physics::Trajectory;

Eigen::Vector3d ToVector(const std::array<double, 3>& a) {
  return {a[0], a[1], a[2]};
}

struct Stroke {
  double t = 0.0;
  TableHalf striker = TableHalf::kRobot;
  double racket_speed = 0.0;
  BallState after;
  std::optional<physics::ContactEvent> landing;
};

class Rally {
 public:
  explicit Rally(const app::AceConfig& config)
      : config_(config),
        predictor_(config.physics),
        racket_model_(config.physics.ball, config.physics.racket),
        solver_(predictor_, racket_model_) {}

  std::optional<Stroke> Strike(const physics::TrajectorySample& at, TableHalf striker, int index) {
    const double side = striker == TableHalf::kRobot ? 1.0 : -1.0;  // direction of the return
    sim::StrikeTarget target;
    target.landing = {side * config_.demo.target_depth,
                      (index % 2 == 0 ? 1.0 : -1.0) * config_.demo.target_y};
    target.face_tilt = config_.demo.face_tilt_deg * std::numbers::pi / 180.0;
    const auto found = solver_.Solve(at.state, striker, target);
    if (!found) return std::nullopt;  // no racket speed puts this ball on the table
    Stroke stroke;
    stroke.t = at.t;
    stroke.striker = striker;
    stroke.racket_speed = found->racket_speed;
    stroke.after = found->after;
    return stroke;
  }

  const BallPredictor& predictor() const { return predictor_; }

 private:
  const app::AceConfig& config_;
  BallPredictor predictor_;
  physics::RacketContactModel racket_model_;
  sim::StrikeSolver solver_;
};

const char* Name(TableHalf half) {
  return half == TableHalf::kRobot ? "robot" : "opponent";
}

}  // namespace

int RunDemo(const app::AceConfig& config, const std::optional<std::filesystem::path>& output,
            std::ostream& out, std::ostream& err) {
  const app::DemoConfig& demo = config.demo;
  const std::filesystem::path path = output.value_or(demo.output);
  Rally rally(config);
  const BallPredictor& predictor = rally.predictor();

  BallState ball{ToVector(demo.start_p), ToVector(demo.start_v), ToVector(demo.start_w)};
  if (const auto problem = predictor.CheckStart(ball)) {
    err << "ace-tool: demo.start: " << *problem << '\n';
    return 2;
  }
  app::BallLogWriter log(path, config.log, config.resolved_yaml);
  std::vector<Stroke> strokes;
  Trajectory trajectory;
  double t = 0.0;
  int bounces = 0;
  std::string ending;
  double end_time = 0.0;
  while (true) {
    predictor.Predict(ball, t, demo.duration, demo.sample_period, trajectory);
    // The receiver is the player the ball flies towards; the ball must bounce on their half.
    const TableHalf receiver = ball.v.x() < 0.0 ? TableHalf::kRobot : TableHalf::kOpponent;
    const double plane = (receiver == TableHalf::kRobot ? -1.0 : 1.0) * demo.strike_plane_x;
    const auto landing = predictor.Landing(trajectory, receiver);
    if (!strokes.empty()) strokes.back().landing = landing;
    const auto crossing = predictor.FirstCrossingX(trajectory, plane);
    const bool playable = landing && crossing && crossing->t > landing->t;
    const double until = playable ? crossing->t : std::numeric_limits<double>::infinity();
    log.WriteTrajectory(trajectory, until);
    for (const auto& event : trajectory.events) {
      bounces += event.t < until && event.surface == physics::ContactSurface::kTable;
    }
    end_time = playable ? crossing->t : trajectory.last.t;
    if (!playable) {
      ending = std::string("the ball did not bounce on the ") + Name(receiver) +
               "'s half and reach the strike plane (" + physics::ToString(trajectory.end) + ")";
      break;
    }
    if (static_cast<int>(strokes.size()) >= demo.max_strikes) {
      ending = "max_strikes reached";
      break;
    }
    auto stroke = rally.Strike(*crossing, receiver, static_cast<int>(strokes.size()));
    if (!stroke) {
      ending =
          std::string("the ") + Name(receiver) + " found no racket speed that returns the ball";
      break;
    }
    physics::ContactEvent hit;
    hit.t = crossing->t;
    hit.surface = physics::ContactSurface::kRacket;
    hit.p = crossing->state.p;
    hit.v_in = crossing->state.v;
    hit.w_in = crossing->state.w;
    hit.v = stroke->after.v;
    hit.w = stroke->after.w;
    log.WriteContact(hit);
    strokes.push_back(*stroke);
    ball = stroke->after;
    t = crossing->t;
  }
  log.Close();

  out << "Ace demo: a rally predicted with the paper's ball models (built-in configuration)\n\n"
      << " stroke   t [s]  striker    racket [m/s]   |v| out [m/s]  |w| out [rad/s]  lands at "
         "(x, y) [m]\n";
  for (std::size_t i = 0; i < strokes.size(); ++i) {
    const Stroke& s = strokes[i];
    char line[160];
    char lands[48] = "-";
    if (s.landing)
      std::snprintf(lands, sizeof lands, "(%+.3f, %+.3f)", s.landing->p.x(), s.landing->p.y());
    std::snprintf(line, sizeof line, " %6zu  %6.3f  %-9s  %12.3f  %14.3f  %15.1f  %s\n", i + 1, s.t,
                  Name(s.striker), s.racket_speed, s.after.v.norm(), s.after.w.norm(), lands);
    out << line;
  }
  const io::McapStatistics stats = io::McapReader(path).Statistics();
  out << "\n strokes: " << strokes.size() << ", table bounces: " << bounces
      << "\n ended:   " << ending << " at t = " << end_time << " s"
      << "\n log:     " << std::filesystem::absolute(path).string() << " (" << stats.message_count
      << " messages in " << stats.chunk_count << " chunks, " << std::filesystem::file_size(path)
      << " bytes)"
      << "\n inspect: ace-tool log info " << path.string() << "\n";
  return 0;
}

}  // namespace ace::tool
