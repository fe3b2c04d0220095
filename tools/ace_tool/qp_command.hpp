// `ace-tool qp solve FILE.json` and `ace-tool qp bench FILE.json [--repeat N]`: the dual
// active-set QP solver (control/qp_solver.hpp) on a problem written as JSON (docs/control.md,
// "QP files").
#pragma once

#include <filesystem>
#include <iosfwd>

namespace ace::tool {

// Prints one JSON object: exit, x, y, objective, iterations, working set. Exit status 0 when
// optimal, 1 for another exit flag; malformed files throw InputError naming the field.
int RunQpSolve(const std::filesystem::path& file, std::ostream& out);

// Solves `repeat` times cold (setup and solve) and warm (solve from the previous working set)
// and prints the median and 99th percentile in microseconds of each.
int RunQpBench(const std::filesystem::path& file, int repeat, std::ostream& out);

}  // namespace ace::tool
