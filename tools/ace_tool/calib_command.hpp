// `ace-tool calib place|observe|solve`: the camera placement search (camera_placement.hpp) on
// perception.placement, the ball's centres in recorded masks, and the bundle adjustment of the
// rig (rig_calibration.hpp).
#pragma once

#include <filesystem>
#include <iosfwd>
#include <set>

#include "ace/app/config.hpp"
#include "ace/perception/camera_placement.hpp"

namespace ace::tool {

// Writes DIR/cam<k>.yaml for every camera and prints one JSON object: the search's evaluations,
// objective and stop, and the coverage on the report grid (points, covered, fraction, the
// fewest views and where). Exit status 0 when every point is covered, 1 otherwise.
int RunCalibPlace(const perception::PlacementConfig& config, const std::filesystem::path& out_dir,
                  std::ostream& out);

// `ace-tool calib observe --log IN.mcap --out OBS.csv`: the ball's centre in every camera's
// recorded masks (/camera/<id>/mask), frame by frame, where exactly one blob passes the shape
// check (the rig's ids from perception.calibration). Prints the counts as JSON.
int RunCalibObserve(const app::AceConfig& config, const std::filesystem::path& log,
                    const std::filesystem::path& csv, std::ostream& out);

// `ace-tool calib solve --observations OBS.csv --out DIR [--fix 0,1] [--intrinsics]`: bundle
// adjustment from perception.calibration's rig; writes DIR/<name>.yaml for every camera and
// prints the reprojection RMS per camera before and after as JSON.
int RunCalibSolve(const app::AceConfig& config, const std::filesystem::path& observations,
                  const std::filesystem::path& out_dir, const std::set<int>& fixed, bool intrinsics,
                  std::ostream& out);

}  // namespace ace::tool
