#!/usr/bin/env bash
# Checks config/systemd/ace-controller.service with systemd's own verifier, against the built
# binary (the unit names the installed path), and prints its security exposure.
#   tools/check_systemd_unit.sh <ace-controller binary> <scratch dir>
# Exit 77 (skipped) where systemd-analyze is not installed.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
binary=$1
scratch=$2
if ! command -v systemd-analyze > /dev/null; then
  echo "check_systemd_unit: systemd-analyze is not installed: skipped"
  exit 77
fi
mkdir -p "$scratch"
unit="$scratch/ace-controller.service"
sed "s|/usr/local/bin/ace-controller|$binary|" "$root/config/systemd/ace-controller.service" > "$unit"
# verify prints warnings for anything it does not accept; treat every line as a failure.
out=$(systemd-analyze verify "$unit" 2>&1 || true)
if [ -n "$out" ]; then
  echo "$out"
  exit 1
fi
systemd-analyze security --offline=yes "$unit" | tail -1
for key in Type=notify WatchdogSec= Restart=on-failure LimitRTPRIO= LimitMEMLOCK= CPUAffinity= \
           ConfigurationDirectory= NoNewPrivileges=yes ProtectSystem=strict CapabilityBoundingSet=; do
  grep -q "^$key" "$unit" || { echo "check_systemd_unit: $key missing"; exit 1; }
done
echo "check_systemd_unit: ok"
