#!/usr/bin/env bash
# The daemon's soak run (ctest -L soak): ace-controller in sim mode for DURATION seconds at 1 kHz,
# armed, recording, then its wake-up latency against cyclictest's on the same machine, at the
# same priority and period (docs/performance.md). Fails if the controller dropped a recorded
# message or its p99 wake-up latency is above 1.5 times cyclictest's. Missed cycles are reported,
# not judged: in sim mode each cycle sleeps again to its middle for the simulated drives, so a
# machine whose wake-up latency exceeds half a period that often misses that many cycles.
#   tools/soak_controller.sh <ace-controller> <scratch dir> [DURATION]
set -euo pipefail
controller=$1
scratch=$2
duration=${3:-600}
mkdir -p "$scratch"
priority=80

echo "soak: ace-controller --mode sim for $duration s"
"$controller" --mode sim --arm --duration "$duration" --record "$scratch/soak.mcap" \
  --set daemon.threads.can.priority=$priority > "$scratch/controller.out" 2> "$scratch/controller.err"
summary=$(tail -1 "$scratch/controller.out")
echo "$summary"
cycles=$(sed -E 's/^ace-controller: ([0-9]+) cycles.*/\1/' <<< "$summary")
missed=$(sed -E 's/.* ([0-9]+) missed.*/\1/' <<< "$summary")
dropped=$(sed -E 's/.*dropped ([0-9]+).*/\1/' <<< "$summary")
p99=$(sed -E 's/.*wake-up latency p50 [0-9]+ us, p99 ([0-9]+) us.*/\1/' <<< "$summary")

status=0
echo "soak: $missed deadlines missed besides $cycles cycles run"
if (( dropped > 0 )); then
  echo "soak: $dropped recorded messages dropped"
  status=1
fi
if command -v cyclictest > /dev/null; then
  loops=$((duration * 1000 / 10))  # a tenth of the duration: cyclictest's figure settles fast
  cyclictest -m -p "$priority" -i 1000 -l "$loops" -h 2000 -q > "$scratch/cyclictest.txt"
  # The histogram's "# 99th percentile" is not printed by rt-tests 2.4; compute it from the bins.
  ct99=$(awk '/^[0-9]/ { n += $2; bins[$1 + 0] = $2 } END {
      target = 0.99 * n; s = 0
      for (i = 0; i < 2000; i++) { s += bins[i]; if (s >= target) { print i; exit } } }' \
      "$scratch/cyclictest.txt")
  ctmax=$(sed -nE 's/^# Max Latencies: *([0-9]+).*/\1/p' "$scratch/cyclictest.txt")
  echo "soak: cyclictest p99 $ct99 us, max $ctmax us; ace-controller p99 $p99 us"
  if (( p99 * 2 > ct99 * 3 + 2 )); then  # p99 > 1.5 x cyclictest's, with 1 us of binning
    echo "soak: the controller's p99 wake-up latency is above 1.5 x cyclictest's"
    status=1
  fi
else
  echo "soak: cyclictest (rt-tests) not installed: no comparison"
fi
exit $status
