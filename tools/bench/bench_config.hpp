// The configuration the benchmarks run on: the built-in default for `ace-bench`, or what
// `ace-tool bench` was given with --config and --set.
#pragma once

#include "ace/app/config.hpp"

namespace ace::bench {

// Set before benchmarks run (not thread-safe; the harness is single-threaded then).
void SetBenchmarkConfig(const app::AceConfig& config);
const app::AceConfig& BenchmarkConfig();

// BenchmarkConfig() with the robot's files and the shot datasets found in the source tree when
// they are not where the working directory says (benchmarks run from anywhere).
app::AceConfig BenchmarkConfigWithSourceTreePaths();

}  // namespace ace::bench
