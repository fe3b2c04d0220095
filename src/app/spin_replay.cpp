// Spin estimation replayed on a log, and its evaluation against the simulator's truth.
#include "ace/app/spin_replay.hpp"

#include <BallPositionMeasurement.h>
#include <GazeState.h>
#include <SpinEstimate.h>
#include <SpinMeasurement.h>
#include <SpinTiming.h>
#include <TruthBall.h>
#include <TruthEvent.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <numbers>
#include <optional>
#include <stdexcept>

#include <Eigen/Geometry>

#include "ace/app/ball_log.hpp"
#include "ace/app/sim_log.hpp"
#include "ace/io/mcap_reader.hpp"
#include "ace/io/mcap_writer.hpp"
#include "ace/msgs/cdr.hpp"
#include "ace/perception/ball_tracker.hpp"
#include "ace/physics/predictor.hpp"
#include "ace/spin/ball_centre.hpp"
#include "ace/spin/cmax.hpp"
#include "ace/spin/gaze.hpp"
#include "ace/spin/spin_fusion.hpp"
#include "log_channels.hpp"

namespace ace::app {

std::string SpinViewTopic(std::size_t view) {
  return "/spin/view/" + std::to_string(view);
}

namespace {

std::array<double, 9> RowMajor(const Eigen::Matrix3d& m) {
  std::array<double, 9> a;
  Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(a.data()) = m;
  return a;
}

// "/gcs/<k>/<leaf>" -> k, or -1.
int GcsUnitOf(const std::string& topic, std::string_view leaf) {
  const std::string prefix = "/gcs/";
  const std::string suffix = "/" + std::string(leaf);
  if (topic.rfind(prefix, 0) != 0 || topic.size() <= prefix.size() + suffix.size() ||
      topic.compare(topic.size() - suffix.size(), suffix.size(), suffix) != 0)
    return -1;
  const std::string k = topic.substr(prefix.size(), topic.size() - prefix.size() - suffix.size());
  if (k.empty() || k.size() > 2 ||
      !std::all_of(k.begin(), k.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return -1;
  return std::stoi(k);
}

// A unit's mirrors and lens at one of its commands, and its virtual camera then.
struct OpticsSample {
  std::int64_t t_ns = 0;
  bool tracking = false;
  Eigen::Matrix3d world_from_camera = Eigen::Matrix3d::Identity();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
};

struct View {
  explicit View(const spin::GcsGeometry& g, spin::SensorGeometry sensor)
      : geometry(g), decoder(sensor) {}
  spin::GcsGeometry geometry;
  spin::Evt3Decoder decoder;
  std::deque<spin::Event> events;     // decoded, not yet behind every window to come
  std::deque<OpticsSample> optics;    // by time
  std::int64_t events_until_ns = -1;  // the log time of the latest events message
  bool seen = false;                  // any events message
  // The view's last estimate with the ball's state then, to start the next window's CMax from.
  bool have_previous = false;
  physics::BallState previous;  // at previous_t_ref, w the estimate
  double previous_t_ref = 0.0;
  std::int64_t previous_end_ns = 0;
  std::uint16_t channel = 0;
};

// The camera at time t: between the two samples around it, the rotation and centre linearly
// (the samples are 2 ms apart: the linear blend of two rotations 10 mrad apart is a rotation to
// 1e-5 rad), clamped at the ends.
void CameraAt(const std::deque<OpticsSample>& samples, std::int64_t t_ns, Eigen::Matrix3d& r,
              Eigen::Vector3d& centre) {
  const auto after =
      std::lower_bound(samples.begin(), samples.end(), t_ns,
                       [](const OpticsSample& s, std::int64_t t) { return s.t_ns < t; });
  if (after == samples.begin() || after == samples.end()) {
    const OpticsSample& s = after == samples.end() ? samples.back() : samples.front();
    r = s.world_from_camera;
    centre = s.centre;
    return;
  }
  const OpticsSample& a = *(after - 1);
  const OpticsSample& b = *after;
  const double f = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  r = (1.0 - f) * a.world_from_camera + f * b.world_from_camera;
  centre = (1.0 - f) * a.centre + f * b.centre;
}

}  // namespace

SpinReplayReport ReplaySpin(const std::filesystem::path& in, const std::filesystem::path& out,
                            const AceConfig& config) {
  const spin::SpinConfig& sc = config.spin;
  const spin::SensorGeometry sensor = config.event_cameras.camera.sensor;
  const double cx = (sensor.width - 1) / 2.0;
  const double cy = (sensor.height - 1) / 2.0;
  const std::int64_t window_ns = std::llround(sc.window * 1e9);
  const std::int64_t period_ns = std::llround(sc.period * 1e9);
  const std::int64_t start_max_age_ns = std::llround(sc.start_max_age * 1e9);
  // A window waits for its last events and for a command after its end (for the mirrors'
  // state); a unit that stops sending holds the others back by at most this.
  const std::int64_t give_up_ns = 5 * period_ns;

  io::McapWriter writer(out, config.log);
  writer.AddMetadata(kConfigMetadataName, {{"yaml", config.resolved_yaml}});
  const std::uint16_t truth_channel =
      AddTypedChannel(writer, "ace::msgs::TruthBall", kTruthBallTopic);
  const std::uint16_t truth_events_channel =
      AddTypedChannel(writer, "ace::msgs::TruthEvent", kTruthEventsTopic);
  const std::uint16_t fused_channel =
      AddTypedChannel(writer, "ace::msgs::SpinEstimate", kSpinFusedTopic);
  const std::uint16_t timing_channel =
      AddTypedChannel(writer, "ace::msgs::SpinTiming", kSpinTimingTopic);
  std::vector<View> views;
  std::vector<std::uint16_t> state_channels;
  for (std::size_t k = 0; k < config.gaze.systems.size(); ++k) {
    views.emplace_back(config.gaze.systems[k], sensor);
    views.back().channel = AddTypedChannel(writer, "ace::msgs::SpinEstimate", SpinViewTopic(k));
    state_channels.push_back(AddTypedChannel(writer, "ace::msgs::GazeState", GcsStateTopic(k)));
  }

  perception::BallTracker tracker(config.physics, config.perception.pipeline.tracker);
  const physics::BallPredictor predictor(config.physics);
  const double position_variance =
      config.sim.ball_position.noise_std * config.sim.ball_position.noise_std;
  spin::CmaxConfig cmax_config = sc.cmax;
  cmax_config.ball_radius = config.physics.ball.radius;
  const spin::CmaxEstimator cmax(cmax_config);
  spin::SpinFusion fusion(sc.fusion);
  // The fast estimate's stand-in (/sensors/spin): its covariance from the sensor model's noise.
  const sim::SpinSensorParams& fast_noise = config.sim.spin;
  bool have_fast = false;
  Eigen::Vector3d fast_w = Eigen::Vector3d::Zero();
  std::int64_t fast_capture_ns = 0;

  SpinReplayReport report;
  std::vector<spin::Event> decoded(1 << 16);
  std::vector<spin::ExternalTrigger> triggers(1 << 15);
  std::vector<std::byte> buffer;
  spin::CmaxWindow window;
  std::optional<std::int64_t> next_end;  // the next window's end [ns]

  const auto process = [&](std::int64_t end, std::int64_t now) {
    const std::int64_t begin = end - window_ns;
    const std::int64_t t_ref_ns = end - window_ns / 2;
    const double t_ref = static_cast<double>(t_ref_ns) * 1e-9;
    const bool tracking =
        tracker.Status(static_cast<double>(now) * 1e-9) == perception::TrackStatus::kTracking;
    perception::TrackedBall ball;
    if (tracking) {
      const perception::TrackedBall& s = tracker.state();
      if (s.t <= t_ref) {
        if (!tracker.StateAt(t_ref, ball)) ball = s;
      } else {  // the track is newer than the window's middle: back along its velocity
        ball = s;
        ball.p = s.p - s.v * (s.t - t_ref);
        ball.t = t_ref;
      }
    }
    for (std::size_t k = 0; k < views.size(); ++k) {
      View& v = views[k];
      if (!v.seen) continue;
      while (!v.events.empty() && v.events.front().t_us * 1000 < begin)
        v.events.pop_front();
      const auto wall_start = std::chrono::steady_clock::now();
      std::string status;
      spin::CmaxResult result;
      Eigen::Vector3d centre_used =
          Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
      std::uint32_t in_window = 0;
      const auto following = [&] {  // the unit's command nearest the middle followed the track
        if (v.optics.empty()) return false;
        const auto it = std::min_element(
            v.optics.begin(), v.optics.end(), [&](const OpticsSample& a, const OpticsSample& b) {
              return std::abs(a.t_ns - t_ref_ns) < std::abs(b.t_ns - t_ref_ns);
            });
        return it->tracking;
      };
      Eigen::Vector3d start = Eigen::Vector3d::Zero();
      bool have_start = false;
      if (v.have_previous && end - v.previous_end_ns <= start_max_age_ns) {
        // The previous estimate flown on to this window: through a bounce the contact model
        // turns it into the spin after it (a pre-bounce start would lead CMax astray).
        physics::BallState flown = v.previous;
        double t = v.previous_t_ref;
        predictor.Advance(flown, t, t_ref, nullptr);
        start = flown.w.allFinite() ? flown.w : v.previous.w;
        have_start = true;
      } else if (have_fast && end - fast_capture_ns <= start_max_age_ns) {
        start = fast_w;
        have_start = true;
      }
      if (!tracking || !following()) {
        status = "no_track";
      } else if (!have_start) {
        status = "no_start";
      } else {
        window.rays.clear();
        window.times.clear();
        window.origins.clear();
        const double f = v.geometry.focal_px;
        const auto last = std::lower_bound(
            v.events.begin(), v.events.end(), end,
            [](const spin::Event& e, std::int64_t t) { return e.t_us * 1000 < t; });
        const auto count = static_cast<std::size_t>(last - v.events.begin());
        // Rays only for the events CMax can use (every stride-th: the rate is steady).
        const std::size_t stride = cmax.EventStride(count, sc.window, start);
        for (std::size_t i = 0; i < count; i += stride) {
          const spin::Event& e = v.events[i];
          const std::int64_t t_ns = e.t_us * 1000;
          Eigen::Matrix3d r;
          Eigen::Vector3d centre;
          CameraAt(v.optics, t_ns + 500, r, centre);  // the microsecond's middle
          window.rays.push_back(
              (r * Eigen::Vector3d((e.x - cx) / f, (e.y - cy) / f, 1.0)).normalized());
          window.origins.push_back(centre);
          window.times.push_back((static_cast<double>(e.t_us) + 0.5) * 1e-6);
        }
        in_window = static_cast<std::uint32_t>(count);
        Eigen::Matrix3d r;
        CameraAt(v.optics, t_ref_ns, r, window.camera_centre);
        window.t_ref = t_ref;
        window.ball_centre = ball.p;
        window.ball_velocity = ball.v;
        if (sc.refine_centre) {
          window.ball_centre =
              spin::RefineBallCentre(window, config.physics.ball.radius,
                                     ball.covariance.topLeftCorner<3, 3>(), f, sc.centre)
                  .centre;
        }
        centre_used = window.ball_centre;
        result = cmax.Estimate(window, start);
        status = result.status == spin::CmaxStatus::kOk ? "ok" : spin::ToString(result.status);
      }
      const std::int64_t processing = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                          std::chrono::steady_clock::now() - wall_start)
                                          .count();
      ++report.windows;
      ++report.statuses[status];
      if (status == "ok") {
        v.have_previous = true;
        v.previous = physics::BallState{window.ball_centre, ball.v, result.w};
        v.previous_t_ref = t_ref;
        v.previous_end_ns = end;
        spin::SpinEstimate estimate;
        estimate.source = spin::SpinSource::kCmax;
        estimate.view = static_cast<int>(k);
        estimate.window_end_ns = end;
        estimate.w = result.w;
        estimate.covariance = result.covariance;
        fusion.Add(estimate);
      }
      msgs::SpinEstimate msg;
      msg.stamp_ns(t_ref_ns);
      msg.window_begin_ns(begin);
      msg.window_end_ns(end);
      msg.available_ns(now);
      msg.view(static_cast<std::uint8_t>(k));
      msg.source("cmax");
      msg.status(status);
      msg.w(ToArray(result.w));
      msg.covariance(RowMajor(result.covariance));
      msg.events(in_window);
      msg.events_used(static_cast<std::uint32_t>(result.events_used));
      msg.iterations(static_cast<std::uint32_t>(result.iterations));
      msg.contrast_gain(result.still_objective > 0.0 ? result.objective / result.still_objective
                                                     : 0.0);
      msg.ball_p(ToArray(centre_used));
      msgs::EncodeCdr(msg, buffer);
      writer.Write(v.channel, LogTime(now), LogTime(t_ref_ns), buffer);
      msgs::SpinTiming timing;
      timing.window_end_ns(end);
      timing.view(static_cast<std::uint8_t>(k));
      timing.processing_ns(processing);
      msgs::EncodeCdr(timing, buffer);
      writer.Write(timing_channel, LogTime(now), LogTime(end), buffer);
    }
    const spin::FusedSpin fused = fusion.Fuse(end);
    msgs::SpinEstimate msg;
    msg.stamp_ns(t_ref_ns);
    msg.window_begin_ns(begin);
    msg.window_end_ns(end);
    msg.available_ns(now);
    msg.view(kFusedSpinView);
    msg.source(!fused.valid ? "none" : (fused.source == spin::SpinSource::kCmax ? "cmax" : "fast"));
    msg.status(fused.valid ? "ok" : "none");
    msg.w(ToArray(fused.w));
    msg.covariance(RowMajor(fused.covariance));
    msg.events(static_cast<std::uint32_t>(fused.views));
    msgs::EncodeCdr(msg, buffer);
    writer.Write(fused_channel, LogTime(now), LogTime(t_ref_ns), buffer);
    ++report.fused;
    if (fused.valid) {
      ++report.fused_valid;
      tracker.SetSpin(fused.w);  // the flight model's spin, as the pipeline's fusion gives it
    }
  };

  const auto ready = [&](std::int64_t end, std::int64_t now) {
    if (now >= end + give_up_ns) return true;
    for (const View& v : views) {
      if (!v.seen) continue;
      if (v.events_until_ns < end || v.optics.empty() || v.optics.back().t_ns < end) return false;
    }
    return true;
  };

  io::McapReader reader(in);
  reader.ReadMessages([&](const io::McapMessage& m) {
    const std::string& topic = m.channel->topic;
    const auto now = static_cast<std::int64_t>(m.log_time_ns);
    if (topic == kBallPositionTopic) {
      msgs::BallPositionMeasurement b;
      if (msgs::DecodeCdr(m.data, b)) {
        tracker.Update(static_cast<double>(b.capture_ns()) * 1e-9, FromArray(b.p()),
                       Eigen::Matrix3d::Identity() * position_variance);
      }
    } else if (topic == kSpinTopic) {
      msgs::SpinMeasurement s;
      if (msgs::DecodeCdr(m.data, s)) {
        have_fast = true;
        fast_w = FromArray(s.w());
        fast_capture_ns = s.capture_ns();
        // One estimate of the whole ball, given as view 0's fast estimate; its covariance is the
        // sensor model's noise: along w its magnitude noise, across it the axis noise.
        spin::SpinEstimate estimate;
        estimate.source = spin::SpinSource::kFast;
        estimate.view = 0;
        estimate.window_end_ns = s.capture_ns();
        estimate.w = fast_w;
        const double along = fast_noise.magnitude_noise_std * fast_noise.magnitude_noise_std +
                             fast_noise.magnitude_bias_std * fast_noise.magnitude_bias_std;
        const double axis = fast_noise.axis_noise_std * fast_noise.axis_noise_std +
                            fast_noise.axis_bias_std * fast_noise.axis_bias_std;
        const double across = std::max(axis * fast_w.squaredNorm(), along);
        const Eigen::Vector3d u =
            fast_w.norm() > 0.0 ? Eigen::Vector3d(fast_w.normalized()) : Eigen::Vector3d::UnitZ();
        estimate.covariance =
            across * Eigen::Matrix3d::Identity() + (along - across) * u * u.transpose();
        fusion.Add(estimate);
      }
    } else if (topic == kTruthBallTopic) {
      writer.Write(truth_channel, m.log_time_ns, m.publish_time_ns, m.data);
    } else if (topic == kTruthEventsTopic) {
      writer.Write(truth_events_channel, m.log_time_ns, m.publish_time_ns, m.data);
      msgs::TruthEvent e;
      // A new episode: a new ball, and its estimates start afresh. The windows still to come
      // that begin before it would hold the pause between episodes, or two balls: skipped.
      if (msgs::DecodeCdr(m.data, e) && e.kind() == msgs::EVENT_EPISODE_START) {
        fusion.Reset();
        have_fast = false;
        for (View& v : views)
          v.have_previous = false;
        const std::int64_t first =
            (e.stamp_ns() + window_ns + period_ns - 1) / period_ns * period_ns;
        if (next_end && *next_end < first) {
          report.skipped += static_cast<std::uint64_t>((first - *next_end) / period_ns);
          next_end = first;
        }
      }
    } else if (const int k = GcsUnitOf(topic, "state");
               k >= 0 && static_cast<std::size_t>(k) < views.size()) {
      writer.Write(state_channels[static_cast<std::size_t>(k)], m.log_time_ns, m.publish_time_ns,
                   m.data);
      msgs::GazeState g;
      if (msgs::DecodeCdr(m.data, g)) {
        View& v = views[static_cast<std::size_t>(k)];
        spin::GcsState state;
        state.mirror = {g.mirror()[0], g.mirror()[1]};
        state.focus = g.focus();
        const perception::CameraCalibration camera =
            spin::VirtualCamera(v.geometry, state, sensor.width, sensor.height);
        OpticsSample sample;
        sample.t_ns = g.stamp_ns();
        sample.tracking = g.tracking();
        sample.world_from_camera = camera.rotation.transpose();
        sample.centre = -camera.rotation.transpose() * camera.translation;
        if (v.optics.empty() || sample.t_ns > v.optics.back().t_ns) v.optics.push_back(sample);
        // Kept while a window to come may need them.
        while (v.optics.size() > 2 && next_end &&
               v.optics[1].t_ns < *next_end - window_ns - period_ns)
          v.optics.pop_front();
      }
    } else if (const int unit = GcsUnitOf(topic, "events");
               unit >= 0 && static_cast<std::size_t>(unit) < views.size() &&
               m.channel->message_encoding == kGcsEventsEncoding) {
      View& v = views[static_cast<std::size_t>(unit)];
      std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(m.data.data()),
                                          m.data.size());
      while (!bytes.empty()) {
        const spin::Evt3Progress p = v.decoder.Decode(bytes, decoded, triggers);
        v.events.insert(v.events.end(), decoded.begin(),
                        decoded.begin() + static_cast<std::ptrdiff_t>(p.events));
        report.events += p.events;
        bytes = bytes.subspan(p.bytes);
        if (p.bytes == 0 && p.events == 0) break;  // (cannot happen with these buffer sizes)
      }
      v.events_until_ns = now;
      if (!v.seen && !v.events.empty()) {
        v.seen = true;
        const std::int64_t first = v.events.front().t_us * 1000;
        const std::int64_t end = (first + window_ns + period_ns - 1) / period_ns * period_ns;
        if (!next_end || end < *next_end) next_end = end;
      }
    }
    while (next_end && ready(*next_end, now)) {
      process(*next_end, now);
      *next_end += period_ns;
    }
  });
  for (View& v : views) {
    v.decoder.Finish();
    report.decoding.push_back(v.decoder.counters());
    report.units += v.seen;
  }
  writer.Close();
  if (report.units == 0) {
    throw std::runtime_error(in.string() +
                             ": no GCS events (/gcs/<k>/events; record them with `ace-tool sim "
                             "run --render events`)");
  }
  return report;
}

namespace {

struct Truth {
  Eigen::Vector3d p;
  Eigen::Vector3d w;
  bool in_flight;
};
using TruthByTime = std::map<std::int64_t, Truth>;

// The truth sample nearest `stamp_ns` (the truth is on the 1 kHz grid, a window's middle need
// not be), within a millisecond; end() if none.
TruthByTime::const_iterator NearestTruth(const TruthByTime& truth, std::int64_t stamp_ns) {
  constexpr std::int64_t kMaxGap = 1'000'000;
  auto after = truth.lower_bound(stamp_ns);
  auto best = truth.end();
  if (after != truth.end()) best = after;
  if (after != truth.begin()) {
    const auto before = std::prev(after);
    if (best == truth.end() || stamp_ns - before->first < best->first - stamp_ns) best = before;
  }
  if (best != truth.end() && std::abs(best->first - stamp_ns) > kMaxGap) return truth.end();
  return best;
}

}  // namespace

SpinEvaluation EvaluateSpin(const std::filesystem::path& replayed, double min_spin) {
  TruthByTime truth;
  std::vector<std::int64_t> contacts;
  struct Estimate {
    int view;
    msgs::SpinEstimate m;
  };
  std::vector<Estimate> estimates;
  std::vector<double> processing;
  std::map<std::pair<std::int64_t, int>, std::int64_t> processing_of;  // (window end, view)
  std::map<int, std::vector<double>> tracking;
  bool any_spin = false;
  io::McapReader reader(replayed);
  reader.ReadMessages([&](const io::McapMessage& m) {
    const std::string& topic = m.channel->topic;
    if (topic == kTruthBallTopic) {
      msgs::TruthBall b;
      if (msgs::DecodeCdr(m.data, b))
        truth[b.stamp_ns()] = {FromArray(b.p()), FromArray(b.w()), b.in_flight()};
    } else if (topic == kTruthEventsTopic) {
      msgs::TruthEvent e;
      if (msgs::DecodeCdr(m.data, e) && e.kind() == msgs::EVENT_CONTACT)
        contacts.push_back(e.stamp_ns());
    } else if (topic == kSpinFusedTopic || topic.rfind("/spin/view/", 0) == 0) {
      any_spin = true;
      Estimate e;
      if (!msgs::DecodeCdr(m.data, e.m)) return;
      e.view = e.m.view() == kFusedSpinView ? -1 : e.m.view();
      estimates.push_back(std::move(e));
    } else if (topic == kSpinTimingTopic) {
      msgs::SpinTiming t;
      if (!msgs::DecodeCdr(m.data, t)) return;
      processing.push_back(static_cast<double>(t.processing_ns()) * 1e-9);
      processing_of[{t.window_end_ns(), t.view()}] = t.processing_ns();
    } else if (const int k = GcsUnitOf(topic, "state"); k >= 0) {
      msgs::GazeState g;
      if (msgs::DecodeCdr(m.data, g) && g.tracking() && std::isfinite(g.tracking_error_px()))
        tracking[k].push_back(g.tracking_error_px());
    }
  });
  if (truth.empty()) throw std::runtime_error(replayed.string() + ": no /truth/ball messages");
  if (!any_spin) {
    throw std::runtime_error(replayed.string() +
                             ": no /spin channels (write them with `ace-tool replay spin`)");
  }
  std::sort(contacts.begin(), contacts.end());

  SpinEvaluation e;
  std::vector<std::vector<double>> magnitude, axis;
  std::vector<double> fused_magnitude, fused_axis, latency, centre;
  const auto score = [&](const msgs::SpinEstimate& m, SpinErrors& errors, std::vector<double>& mags,
                         std::vector<double>& axes) {
    if (m.status() != "ok") return;
    ++errors.estimates;
    const auto t = NearestTruth(truth, m.stamp_ns());
    const auto contact = std::lower_bound(contacts.begin(), contacts.end(), m.window_begin_ns());
    if (contact != contacts.end() && *contact <= m.window_end_ns()) {
      ++errors.straddling;
      return;
    }
    if (t == truth.end()) {
      ++errors.no_truth;
      return;
    }
    if (!t->second.in_flight || t->second.w.norm() < min_spin) {
      ++errors.slow;
      return;
    }
    const Eigen::Vector3d w = FromArray(m.w());
    const Eigen::Vector3d& w_true = t->second.w;
    mags.push_back(std::abs(w.norm() - w_true.norm()) / w_true.norm() * 100.0);
    const double c = std::clamp(w.normalized().dot(w_true.normalized()), -1.0, 1.0);
    axes.push_back(std::acos(c) * 180.0 / std::numbers::pi);
  };
  for (const Estimate& est : estimates) {
    if (est.view < 0) {
      score(est.m, e.fused, fused_magnitude, fused_axis);
      continue;
    }
    const auto k = static_cast<std::size_t>(est.view);
    if (e.views.size() <= k) {
      e.views.resize(k + 1);
      magnitude.resize(k + 1);
      axis.resize(k + 1);
    }
    ++e.statuses[est.m.status()];
    if (const auto t = NearestTruth(truth, est.m.stamp_ns());
        est.m.status() == "ok" && t != truth.end())
      centre.push_back((FromArray(est.m.ball_p()) - t->second.p).norm());
    if (est.m.status() == "ok") {
      // The wait for the window's inputs, on the log's clock, plus the wall time of the work.
      const auto work = processing_of.find({est.m.window_end_ns(), est.view});
      const std::int64_t ns = est.m.available_ns() - est.m.window_end_ns() +
                              (work != processing_of.end() ? work->second : 0);
      latency.push_back(static_cast<double>(ns) * 1e-9);
    }
    score(est.m, e.views[k], magnitude[k], axis[k]);
  }
  for (std::size_t k = 0; k < e.views.size(); ++k) {
    e.views[k].magnitude = Summarise(std::move(magnitude[k]));
    e.views[k].axis = Summarise(std::move(axis[k]));
  }
  e.fused.magnitude = Summarise(std::move(fused_magnitude));
  e.fused.axis = Summarise(std::move(fused_axis));
  e.latency = Summarise(std::move(latency));
  e.centre = Summarise(std::move(centre));
  e.processing = Summarise(std::move(processing));
  for (const auto& [k, errors] : tracking) {
    if (e.tracking.size() <= static_cast<std::size_t>(k)) {
      e.tracking.resize(static_cast<std::size_t>(k) + 1);
      e.tracking_within_20px.resize(static_cast<std::size_t>(k) + 1,
                                    std::numeric_limits<double>::quiet_NaN());
    }
    const auto within =
        std::count_if(errors.begin(), errors.end(), [](double x) { return x <= 20.0; });
    e.tracking_within_20px[static_cast<std::size_t>(k)] =
        static_cast<double>(within) / static_cast<double>(errors.size());
    e.tracking[static_cast<std::size_t>(k)] = Summarise(errors);
  }
  return e;
}

}  // namespace ace::app
