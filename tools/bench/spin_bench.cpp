// Benchmarks of the event-camera path (issue 5) on one core. The time surface: adding events
// and rendering one 15 ms window of the 320 x 320 crop. EVT 3.0 decoding against the
// issue's 50 million events/s: a ball-like stream (edges of a spinning ball in the 320 x 320
// crop: same-microsecond runs of neighbouring columns, encoded as vectors, as a sensor does)
// and the worst case for the decoder per event (every event alone on its row and microsecond:
// TIME_LOW, ADDR_Y, ADDR_X, 6 bytes each). Both from a fixed seed. And one gaze-control update.
#include <algorithm>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "ace/core/random.hpp"
#include "ace/perception/ball_tracker.hpp"
#include "ace/spin/evt3.hpp"
#include "ace/spin/gaze.hpp"
#include "ace/spin/time_surface.hpp"

namespace {

using namespace ace::spin;

constexpr SensorGeometry kCrop{320, 320};
constexpr std::size_t kEvents = 1 << 20;

std::vector<std::uint8_t> EncodeAll(const std::vector<Event>& events) {
  Evt3Encoder encoder;
  std::vector<std::uint8_t> bytes;
  encoder.Encode(events, bytes);
  return bytes;
}

// About 33 million events/s (a hard case) from a ball 120 px across: each microsecond, rows of its
// disc with runs of 2..20 events of one polarity, mostly adjacent columns.
std::vector<std::uint8_t> BallStream() {
  ace::core::Rng rng(5);
  std::vector<Event> events;
  std::int64_t t_us = 0;
  while (events.size() < kEvents) {
    ++t_us;
    const int rows = static_cast<int>(rng.Uniform(1.0, 6.0));
    for (int r = 0; r < rows; ++r) {
      const auto y = static_cast<std::uint16_t>(rng.Uniform(100.0, 220.0));
      const auto polarity = static_cast<std::uint8_t>(rng.Bernoulli(0.5) ? 1 : 0);
      auto x = static_cast<std::uint16_t>(rng.Uniform(100.0, 200.0));
      const int run = static_cast<int>(rng.Uniform(2.0, 21.0));
      for (int k = 0; k < run && x < kCrop.width; ++k) {
        events.push_back(Event{t_us, x, y, polarity});
        x = static_cast<std::uint16_t>(x + (rng.Bernoulli(0.8) ? 1 : 2 + rng.Uniform(0.0, 4.0)));
      }
    }
  }
  return EncodeAll(events);
}

std::vector<std::uint8_t> LoneEventStream() {
  ace::core::Rng rng(6);
  std::vector<Event> events;
  std::uint16_t y = 0;
  for (std::int64_t t_us = 0; events.size() < kEvents; ++t_us) {
    y = static_cast<std::uint16_t>((y + 1 + static_cast<int>(rng.Uniform(0.0, 50.0))) %
                                   kCrop.height);
    events.push_back(Event{t_us, static_cast<std::uint16_t>(rng.Uniform(0.0, 320.0)), y,
                           static_cast<std::uint8_t>(rng.Bernoulli(0.5) ? 1 : 0)});
  }
  return EncodeAll(events);
}

void DecodeStream(benchmark::State& state, const std::vector<std::uint8_t>& stream) {
  std::vector<Event> events(stream.size() * (kEvt3MaxEventsPerWord / 2) + kEvt3MaxEventsPerWord);
  std::vector<ExternalTrigger> triggers(16);
  std::size_t decoded = 0;
  for (auto _ : state) {
    Evt3Decoder decoder(kCrop);
    decoded = decoder.Decode(stream, events, triggers).events;
    benchmark::DoNotOptimize(events.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * decoded));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * stream.size()));
  state.counters["bytes_per_event"] =
      static_cast<double>(stream.size()) / static_cast<double>(decoded);
}

// The slowest repetition, beside Google Benchmark's median: the throughput figures' worst case.
double Slowest(const std::vector<double>& v) {
  return *std::max_element(v.begin(), v.end());
}

void BM_SpinEvt3DecodeBallStream(benchmark::State& state) {
  static const std::vector<std::uint8_t> stream = BallStream();
  DecodeStream(state, stream);
}
BENCHMARK(BM_SpinEvt3DecodeBallStream)
    ->Unit(benchmark::kMillisecond)
    ->ComputeStatistics("max", Slowest);

void BM_SpinEvt3DecodeLoneEvents(benchmark::State& state) {
  static const std::vector<std::uint8_t> stream = LoneEventStream();
  DecodeStream(state, stream);
}
BENCHMARK(BM_SpinEvt3DecodeLoneEvents)
    ->Unit(benchmark::kMillisecond)
    ->ComputeStatistics("max", Slowest);

void BM_SpinEvt3EncodeBallStream(benchmark::State& state) {
  static const std::vector<std::uint8_t> stream = BallStream();
  const std::vector<Event> events = DecodeEvt3(stream, kCrop).events;
  std::vector<std::uint8_t> out;
  out.reserve(stream.size());
  for (auto _ : state) {
    out.clear();
    Evt3Encoder encoder;
    encoder.Encode(events, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * events.size()));
}
BENCHMARK(BM_SpinEvt3EncodeBallStream)
    ->Unit(benchmark::kMillisecond)
    ->ComputeStatistics("max", Slowest);

// The ball stream's events (about 33 million/s) moved into the default crop of a 1280 x 720
// sensor.
std::vector<Event> CropEvents() {
  std::vector<Event> events = DecodeEvt3(BallStream(), kCrop).events;
  const TimeSurfaceConfig config;
  for (Event& e : events) {
    e.x = static_cast<std::uint16_t>(e.x + config.crop_x);
    e.y = static_cast<std::uint16_t>(e.y + config.crop_y);
  }
  return events;
}

void BM_SpinTimeSurfaceAdd(benchmark::State& state) {
  static const std::vector<Event> events = CropEvents();
  TimeSurface surface;
  for (auto _ : state) {
    surface.Clear();
    surface.Add(events);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * events.size()));
}
BENCHMARK(BM_SpinTimeSurfaceAdd)->Unit(benchmark::kMillisecond)->ComputeStatistics("max", Slowest);

// One window's rendering after 15 ms of events (the scan of both 320 x 320 planes).
void BM_SpinTimeSurfaceRender(benchmark::State& state) {
  static const std::vector<Event> events = CropEvents();
  TimeSurface surface;
  const std::int64_t end = events.front().t_us + surface.config().window_us;
  std::size_t n = 0;
  while (n < events.size() && events[n].t_us <= end)
    ++n;
  surface.Add(std::span(events).first(n));
  std::vector<float> image(surface.size());
  std::uint32_t active = 0;
  for (auto _ : state) {
    const std::optional<TimeSurfaceStats> stats = surface.Render(end, image);
    active = stats->active_on + stats->active_off;
    benchmark::DoNotOptimize(image.data());
  }
  state.counters["active_pixels"] = active;
  state.counters["events_in_window"] = static_cast<double>(n);
}
BENCHMARK(BM_SpinTimeSurfaceRender)
    ->Unit(benchmark::kMicrosecond)
    ->ComputeStatistics("max", Slowest);

// Gaze control, per unit and command (500 Hz per unit, three units): one controller update
// against a tracker holding a track (one prediction, two aims and the focus), 8 to 14 ms after
// the track's latest point (the perception's latency and a frame period), each aim starting
// from the previous command 2 ms before.
void BM_SpinGazeUpdate(benchmark::State& state) {
  const ace::core::ConfigDocument doc =
      ace::core::ConfigDocument::FromFile(std::string(ACE_SOURCE_DIR) + "/config/default.yaml");
  const GazeConfig config = ParseGazeConfig(doc.Root().Child("gcs"));
  const ace::physics::PhysicsParams physics;
  ace::perception::BallTracker tracker(physics, ace::perception::BallTrackerSettings{});
  const Eigen::Vector3d p0(1.4, 0.3, 1.0);
  const Eigen::Vector3d v(-10.0, -0.4, 1.5);
  for (int i = 0; i < 10; ++i) {
    const double t = 0.005 * i;
    tracker.Update(t, p0 + v * t + Eigen::Vector3d(0, 0, -4.9 * t * t),
                   Eigen::Matrix3d::Identity() * 4e-6);
  }
  GazeController controller(config.systems[0], config);
  int step = 0;
  for (auto _ : state) {
    const double now = 0.053 + 0.002 * (step++ % 4);  // the latest point is at 0.045 s
    const GazeCommand command = controller.Update(now, tracker);
    benchmark::DoNotOptimize(command);
  }
  state.counters["tracking"] =
      static_cast<double>(controller.counters().commands - controller.counters().home) /
      static_cast<double>(controller.counters().commands);
}
BENCHMARK(BM_SpinGazeUpdate)->Unit(benchmark::kMicrosecond)->ComputeStatistics("max", Slowest);

}  // namespace
