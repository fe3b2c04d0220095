// Storage of the benchmarks' configuration.
#include "bench_config.hpp"

#include <filesystem>
#include <optional>
#include <string>

namespace ace::bench {
namespace {
std::optional<app::AceConfig>& Stored() {
  static std::optional<app::AceConfig> config;
  return config;
}
std::string InSourceTree(const std::string& path) {
  if (std::filesystem::path(path).is_absolute() || std::filesystem::exists(path)) return path;
  return (std::filesystem::path(ACE_SOURCE_DIR) / path).string();
}

}  // namespace

app::AceConfig BenchmarkConfigWithSourceTreePaths() {
  app::AceConfig config = BenchmarkConfig();
  config.world.robot.urdf = InSourceTree(config.world.robot.urdf);
  config.world.robot.collision = InSourceTree(config.world.robot.collision);
  config.shots.synthetic_file = InSourceTree(config.shots.synthetic_file);
  config.shots.human_file = InSourceTree(config.shots.human_file);
  return config;
}

void SetBenchmarkConfig(const app::AceConfig& config) {
  Stored() = config;
}

const app::AceConfig& BenchmarkConfig() {
  if (!Stored()) Stored() = app::LoadAceConfig({}, {});
  return *Stored();
}

}  // namespace ace::bench
