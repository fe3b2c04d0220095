#!/usr/bin/env bash
# One entry point for setting up, building, testing and demonstrating Ace on Debian 12.
#
#   tools/dev.sh test    install missing packages, build (Release and ASan+UBSan), run ctest
#   tools/dev.sh demo    install missing packages, build Release, run the embedded-default demo
#                        (a predicted rally, 20 simulated episodes with the robot, then
#                        ace-controller in sim mode for 5 s against the simulated court)
#   tools/dev.sh build   install missing packages, build Release only
#   tools/dev.sh install build Release, install ace-controller and ace-tool, the robot files, the
#                        configuration overlay (kept if present) and the systemd unit
#
# Environment: ACE_JOBS (parallel build jobs, default 2), CI=true turns warnings into errors.
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
jobs=${ACE_JOBS:-2}
release_dir="$root/build"
sanitize_dir="$root/build-asan"

# Every Debian 12 package the build, the tests and the demo need. Keep in step with the
# find_package() calls in CMakeLists.txt and with docs/building.md.
packages=(
  build-essential cmake pkg-config
  libeigen3-dev libyaml-cpp-dev libzstd-dev
  libfastcdr-dev libfastrtps-dev fastddsgen
  libcli11-dev nlohmann-json3-dev
  libopencv-dev libonnx-dev libprotobuf-dev libceres-dev
  liburdfdom-dev liborocos-kdl-dev libsystemd-dev rt-tests
  qemu-system-x86 busybox-static cpio can-utils iproute2 xz-utils binutils
  libgtest-dev libgmock-dev libbenchmark-dev
)

install_packages() {
  local missing=() p
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
  done
  ((${#missing[@]})) || return 0
  local sudo=""
  [ "$(id -u)" -eq 0 ] || sudo=sudo
  echo "dev.sh: installing ${missing[*]}"
  $sudo apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
}

werror=OFF
[ "${CI:-}" = "true" ] && werror=ON

build() {  # build <dir> <cmake args...>
  local dir=$1
  shift
  cmake -S "$root" -B "$dir" -DACE_WERROR="$werror" "$@"
  cmake --build "$dir" -j "$jobs"
}

run_tests() {  # run_tests <dir> <ctest args...>
  local dir=$1
  shift
  ctest --test-dir "$dir" --output-on-failure -j "$jobs" -LE soak "$@"
}

cmd=${1:-}
case "$cmd" in
  build)
    install_packages
    build "$release_dir" -DCMAKE_BUILD_TYPE=Release
    ;;
  test)
    install_packages
    build "$release_dir" -DCMAKE_BUILD_TYPE=Release
    run_tests "$release_dir"
    build "$sanitize_dir" -DCMAKE_BUILD_TYPE=Debug -DACE_SANITIZE=ON
    ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
      run_tests "$sanitize_dir"
    ;;
  install)
    install_packages
    build "$release_dir" -DCMAKE_BUILD_TYPE=Release
    sudo=""
    [ "$(id -u)" -eq 0 ] || sudo=sudo
    prefix=${ACE_PREFIX:-/usr/local}
    $sudo install -D -m 0755 "$release_dir/bin/ace-controller" "$prefix/bin/ace-controller"
    $sudo install -D -m 0755 "$release_dir/bin/ace-tool" "$prefix/bin/ace-tool"
    # The working directory of the service: the files the configuration names by relative path.
    $sudo mkdir -p "$prefix/share/ace"
    $sudo cp -r "$root/config" "$root/calibration" "$prefix/share/ace/"
    $sudo install -d -m 0755 /etc/ace
    if [ -e /etc/ace/ace.yaml ]; then
      echo "dev.sh: keeping /etc/ace/ace.yaml"
    else
      $sudo install -m 0644 "$root/config/ace.yaml.example" /etc/ace/ace.yaml
    fi
    $sudo install -D -m 0644 "$root/config/systemd/ace-controller.service" \
      /etc/systemd/system/ace-controller.service
    if [ -d /run/systemd/system ]; then
      $sudo systemctl daemon-reload
      echo "dev.sh: installed; start with: systemctl enable --now ace-controller"
    else
      echo "dev.sh: installed (systemd is not running here: the unit is in place for the next boot)"
    fi
    ;;
  demo)
    install_packages
    build "$release_dir" -DCMAKE_BUILD_TYPE=Release
    shift
    cd "$root"
    "$release_dir/bin/ace-tool" demo --output build/ace-demo.mcap "$@"
    # Then the simulated court with the robot: 20 episodes of the scripted striker, recorded.
    echo
    "$release_dir/bin/ace-tool" sim run --shots 20 --robot scripted --out build/ace-sim.mcap
    # Then the daemon in sim mode for 5 s: the court's shots in real time, the cameras' datagrams
    # over UDP into its perception thread, the CAN cycle on the simulated drives, recorded.
    echo
    exec "$release_dir/bin/ace-controller" --duration 5 --set daemon.perception.ports=[0] \
      --set daemon.court.enabled=true --record build/ace-controller-sim.mcap
    ;;
  *)
    echo "usage: tools/dev.sh {test|demo|build|install}" >&2
    exit 2
    ;;
esac
