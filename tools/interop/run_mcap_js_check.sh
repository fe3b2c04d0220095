#!/usr/bin/env bash
# Interoperability check of our MCAP logs with the common JavaScript readers (npm packages
# @mcap/core, @foxglove/omgidl-parser, @foxglove/omgidl-serialization, fzstd), installed into a
# cache directory of the build tree. Exits 77 (ctest: skipped) when node or the npm registry is
# not available, 1 when a message disagrees.
#
# Usage: tools/interop/run_mcap_js_check.sh ACE_TOOL WORK_DIR
set -euo pipefail
tool=$1
work=$2
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
if ! command -v node > /dev/null || ! command -v npm > /dev/null; then
  echo "SKIPPED: node and npm are not installed"
  exit 77
fi
mkdir -p "$work"
cd "$work"
if [ ! -d node_modules/@mcap/core ]; then
  npm init -y > /dev/null
  if ! npm install --no-audit --no-fund @mcap/core@2.2.2 @foxglove/omgidl-parser@1.1.0 \
      @foxglove/omgidl-serialization@1.0.3 fzstd@0.1.1 > npm.log 2>&1; then
    echo "SKIPPED: npm install failed (registry not reachable?); see $work/npm.log"
    exit 77
  fi
fi
"$tool" demo --output demo.mcap > /dev/null
"$tool" log cat demo.mcap > reference.jsonl
NODE_PATH="$work/node_modules" node "$here/mcap_js_check.js" demo.mcap reference.jsonl
# The simulator's log: every truth and sensor type (data paths from the source tree).
source_dir=$(cd "$here/../.." && pwd)
"$tool" --set sim.robot.urdf="$source_dir/config/robot/ace.urdf" \
  --set sim.robot.collision="$source_dir/config/robot/collision.yaml" \
  --set sim.shots.synthetic_file="$source_dir/config/shots/synthetic.csv" \
  --set sim.shots.human_file="$source_dir/config/shots/human.csv" \
  sim run --shots 3 --robot scripted --out sim.mcap > /dev/null
"$tool" log cat sim.mcap > sim_reference.jsonl
NODE_PATH="$work/node_modules" node "$here/mcap_js_check.js" sim.mcap sim_reference.jsonl
