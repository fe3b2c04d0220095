// Runs the registered Google Benchmark cases of one suite (a name prefix).
#include "bench_command.hpp"

#include <benchmark/benchmark.h>

#include "bench_config.hpp"

namespace ace::tool {

int RunBenchmarks(const std::string& suite, const std::vector<std::string>& benchmark_args,
                  const app::AceConfig& config) {
  bench::SetBenchmarkConfig(config);
  std::vector<std::string> args = {"ace-tool bench"};
  if (suite == "physics") args.push_back("--benchmark_filter=^BM_Physics");
  if (suite == "mcap") args.push_back("--benchmark_filter=^BM_Mcap");
  if (suite == "robot") args.push_back("--benchmark_filter=^BM_Robot");
  if (suite == "sim") args.push_back("--benchmark_filter=^BM_Sim");
  if (suite == "control") args.push_back("--benchmark_filter=^BM_(Qp|Control)");
  if (suite == "perception") args.push_back("--benchmark_filter=^BM_Perception");
  if (suite == "spin") args.push_back("--benchmark_filter=^BM_Spin");
  if (suite == "policy") args.push_back("--benchmark_filter=^BM_Policy");
  for (const std::string& arg : benchmark_args) {
    if (arg != "--") args.push_back(arg);  // the separator itself is ours, not Google Benchmark's
  }
  std::vector<char*> argv;
  for (std::string& arg : args)
    argv.push_back(arg.data());
  int argc = static_cast<int>(argv.size());
  benchmark::Initialize(&argc, argv.data());
  if (benchmark::ReportUnrecognizedArguments(argc, argv.data())) return 2;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

}  // namespace ace::tool
