// ace-tool calib place, observe and solve.
#include "calib_command.hpp"

#include <limits>
#include <ostream>
#include <stdexcept>
#include <vector>

#include <nlohmann/json.hpp>

#include "ace/app/sim_log.hpp"
#include "ace/io/mcap_reader.hpp"
#include "ace/perception/ball_candidates.hpp"
#include "ace/perception/frame_assembler.hpp"
#include "ace/perception/mask_blobs.hpp"
#include "ace/perception/rig_calibration.hpp"

namespace ace::tool {

int RunCalibPlace(const perception::PlacementConfig& config, const std::filesystem::path& out_dir,
                  std::ostream& out) {
  const perception::PlacementResult result = perception::PlaceCameras(config);
  std::filesystem::create_directories(out_dir);
  nlohmann::json files = nlohmann::json::array();
  for (const perception::CameraCalibration& camera : result.cameras) {
    const std::filesystem::path path = out_dir / (camera.name + ".yaml");
    perception::WriteCalibration(path, camera);
    files.push_back(path.string());
  }
  const perception::CoverageReport& r = result.report;
  nlohmann::json report = {
      {"evaluations", result.search.evaluations},
      {"objective", result.search.f},
      {"stop", perception::ToString(result.search.stop)},
      {"points", r.points},
      {"covered", r.covered},
      {"fraction", r.Fraction()},
      {"fewest_views", r.fewest},
      {"fewest_at", {r.worst.x(), r.worst.y(), r.worst.z()}},
      {"points_by_views", r.by_views},
      {"files", files},
  };
  out << report.dump() << '\n';
  return r.covered == r.points ? 0 : 1;
}

int RunCalibObserve(const app::AceConfig& config, const std::filesystem::path& log,
                    const std::filesystem::path& csv, std::ostream& out) {
  perception::FrameAssemblerSettings assembly;
  std::vector<perception::CameraCalibration> rig =
      perception::ReadRigCalibrations(config.perception.calibration);
  for (const perception::CameraCalibration& c : rig)
    assembly.camera_ids.push_back(static_cast<std::uint16_t>(c.id));
  perception::FrameAssembler assembler(assembly);
  perception::MaskBlobExtractor extractor(config.perception.pipeline.max_runs_per_mask);
  std::vector<perception::BallObservation> observations;
  std::size_t ambiguous = 0;
  std::size_t datagrams = 0;
  const auto take = [&](const perception::AssembledFrame& frame) {
    for (std::size_t k = 0; k < frame.masks.size(); ++k) {
      const perception::AssembledMask& mask = frame.masks[k];
      if (!mask.complete) continue;
      perception::BallExpectation anywhere;
      anywhere.min_radius = config.perception.pipeline.acquisition_min_radius;
      anywhere.max_radius = config.perception.pipeline.acquisition_max_radius;
      anywhere.width = rig[k].width;
      anywhere.height = rig[k].height;
      const auto blobs = extractor.Extract(mask.runs);
      perception::BallCandidateCounts counts;
      const auto chosen = perception::SelectBallCandidate(
          blobs, anywhere, config.perception.pipeline.shape, &counts);
      if (!chosen) continue;
      if (counts.by_shape[static_cast<int>(perception::BallShape::kBall)] != 1) {
        ++ambiguous;  // a false blob that passes for a ball: which is the ball is not known
        continue;
      }
      observations.push_back({frame.trigger_index, rig[k].id, blobs[*chosen].u, blobs[*chosen].v});
    }
  };
  io::McapReader reader(log);
  reader.ReadMessages([&](const io::McapMessage& m) {
    if (m.channel->message_encoding != app::kCameraMaskEncoding) return;
    ++datagrams;
    const auto now = static_cast<std::int64_t>(m.log_time_ns);
    while (const auto frame = assembler.Pop(now))
      take(*frame);
    assembler.Push({reinterpret_cast<const std::uint8_t*>(m.data.data()), m.data.size()}, now);
    while (const auto frame = assembler.Pop(now))
      take(*frame);
  });
  while (const auto frame = assembler.Pop(std::numeric_limits<std::int64_t>::max()))
    take(*frame);
  if (datagrams == 0) {
    throw std::runtime_error(log.string() +
                             ": no camera masks (/camera/<id>/mask; record them "
                             "with `ace-tool sim run --render cameras`)");
  }
  perception::WriteBallObservations(csv, observations);
  const nlohmann::json j = {{"datagrams", datagrams},
                            {"frames", assembler.counts().frames},
                            {"observations", observations.size()},
                            {"ambiguous", ambiguous},
                            {"file", csv.string()}};
  out << j.dump() << '\n';
  return 0;
}

int RunCalibSolve(const app::AceConfig& config, const std::filesystem::path& observations,
                  const std::filesystem::path& out_dir, const std::set<int>& fixed, bool intrinsics,
                  std::ostream& out) {
  perception::RigCalibrationSettings settings;
  settings.fixed_cameras = fixed;
  settings.intrinsics = intrinsics;
  const perception::RigCalibrationResult r =
      perception::CalibrateRig(perception::ReadRigCalibrations(config.perception.calibration),
                               perception::ReadBallObservations(observations), settings);
  std::filesystem::create_directories(out_dir);
  nlohmann::json cameras = nlohmann::json::array();
  for (std::size_t k = 0; k < r.cameras.size(); ++k) {
    const std::filesystem::path path = out_dir / (r.cameras[k].name + ".yaml");
    perception::WriteCalibration(path, r.cameras[k]);
    const perception::CameraResidual& c = r.residuals[k];
    cameras.push_back({{"camera_id", c.camera_id},
                       {"fixed", fixed.count(c.camera_id) > 0},
                       {"observations", c.observations},
                       {"rms_before_px", c.rms_before},
                       {"rms_after_px", c.rms_after},
                       {"file", path.string()}});
  }
  const nlohmann::json j = {{"frames", r.frames},         {"frames_dropped", r.frames_dropped},
                            {"iterations", r.iterations}, {"intrinsics", intrinsics},
                            {"cameras", cameras},         {"ceres", r.report}};
  out << j.dump() << '\n';
  return 0;
}

}  // namespace ace::tool
