// The CiA 402 master and simulated drives through the kernel's CAN stack, each on its own
// SocketCAN socket, cycling on a 1 kHz grid of CLOCK_MONOTONIC deadlines, the drives answering
// 400 us into each cycle as separate devices would; can-utils' candump records the bus as an
// independent witness and cansend injects frames. QEMU without KVM runs well below 1 kHz: the
// deadlines it cannot keep are skipped and counted, and every cycle that runs must still get
// every drive's answer. Needs vcan0..vcan2: it runs in the VM of tools/can_vm.sh (ctest CanVm.*)
// and skips, saying why, where the kernel has no CAN.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "ace/core/clock.hpp"
#include "ace/core/periodic_timer.hpp"
#include "ace/io/cia402_master.hpp"
#include "ace/io/socket_can_bus.hpp"
#include "ace/sim/cia402_drive.hpp"
#include "vcan.hpp"

extern char** environ;

namespace ace::sim {
namespace {

constexpr std::int64_t kMs = 1'000'000;

// A master and `drives` simulated drives on one interface, each with its own socket.
class KernelBusRig {
 public:
  KernelBusRig(const std::string& interface, bool fd, int drives) : drives_count_(drives) {
    io::SocketCanOptions socket;
    socket.interface = interface;
    socket.fd = fd;
    master_bus_ = std::make_unique<io::SocketCanBus>(socket);
    io::Cia402MasterOptions options;
    options.bus_name = interface;
    options.fd = fd;
    options.rates = fd ? io::CanBitRates{1e6, 5e6} : io::CanBitRates{1e6, 1e6};
    for (int i = 0; i < drives; ++i) {
      const auto node = static_cast<std::uint8_t>(i + 1);
      options.drives.push_back({"joint" + std::to_string(i), node, 1e5, fd});
      drive_buses_.push_back(std::make_unique<io::SocketCanBus>(socket));
      Cia402DriveOptions d;
      d.node = node;
      d.fd = fd;
      d.dynamics = {"joint", 60.0, 0.9, 0.003};
      d.initial = {0.1 * node, 0.0};
      drives_.push_back(std::make_unique<SimulatedCia402Drive>(*drive_buses_.back(), clock_, d));
    }
    master_ = std::make_unique<io::Cia402Master>(*master_bus_, clock_, options);
    master_->RequestEnable(true);
    setpoints_.resize(static_cast<std::size_t>(drives));
  }

  // Runs `cycles` deadlines of the grid. `before` (optional) runs before each cycle's
  // master.Cycle with the deadline index and may change the setpoints; `after` runs once the
  // drives have answered. Once every drive is enabled the setpoints follow a 1 Hz sine.
  void Run(int cycles, const std::function<void(int)>& before = {},
           const std::function<void(int)>& after = {}) {
    core::PeriodicTimer timer(clock_, kMs, clock_.NowNs() + kMs);
    for (int k = 0; k < cycles; ++k) {
      const core::PeriodicTick tick = timer.WaitNext();
      deadline_ = tick.deadline_ns;
      if (enabled_at_ >= 0) {
        const double t = (k - enabled_at_) * 1e-3;
        for (std::size_t i = 0; i < setpoints_.size(); ++i) {
          setpoints_[i].position = 0.1 * static_cast<double>(i + 1) + 0.1 * std::sin(2 * M_PI * t);
          setpoints_[i].velocity = 0.1 * 2 * M_PI * std::cos(2 * M_PI * t);
        }
      }
      if (before) before(k);
      master_->Cycle(enabled_at_ >= 0 ? std::span<const io::DriveSetpoint>(setpoints_)
                                      : std::span<const io::DriveSetpoint>());
      clock_.SleepUntil(tick.deadline_ns + 400'000);
      for (auto& d : drives_)
        d->Poll();
      if (enabled_at_ < 0 && master_->AllOperationEnabled()) enabled_at_ = k;
      if (after) after(k);
    }
    cycles_run_ += timer.cycles_run();
    missed_ += timer.missed_total();
  }

  io::Cia402Master& master() { return *master_; }
  io::SocketCanBus& master_bus() { return *master_bus_; }
  SimulatedCia402Drive& drive(int i) { return *drives_[static_cast<std::size_t>(i)]; }
  int drives() const { return drives_count_; }
  const std::vector<io::DriveSetpoint>& setpoints() const { return setpoints_; }
  int enabled_at() const { return enabled_at_; }
  std::int64_t deadline_ns() const { return deadline_; }
  std::int64_t cycles_run() const { return cycles_run_; }
  std::int64_t missed() const { return missed_; }

  // Frames every socket of the rig has sent.
  std::uint64_t frames_sent() const {
    std::uint64_t n = master_bus_->counters().tx_frames;
    for (const auto& b : drive_buses_)
      n += b->counters().tx_frames;
    return n;
  }

 private:
  core::MonotonicClock clock_;
  int drives_count_;
  std::unique_ptr<io::SocketCanBus> master_bus_;
  std::vector<std::unique_ptr<io::SocketCanBus>> drive_buses_;
  std::vector<std::unique_ptr<SimulatedCia402Drive>> drives_;
  std::unique_ptr<io::Cia402Master> master_;
  std::vector<io::DriveSetpoint> setpoints_;
  int enabled_at_ = -1;
  std::int64_t deadline_ = 0;
  std::int64_t cycles_run_ = 0;
  std::int64_t missed_ = 0;
};

// Starts a can-utils program (searched on PATH), its stdout to `out` if given. Returns its pid,
// or -1 with the reason in `problem`.
pid_t Spawn(const std::vector<std::string>& args, const std::string& out, std::string& problem) {
  std::vector<char*> argv;
  for (const std::string& a : args)
    argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (!out.empty()) {
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, out.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
  }
  pid_t pid = -1;
  const int error = posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (error != 0) {
    problem = args[0] + ": " + std::strerror(error);
    return -1;
  }
  return pid;
}

// Waits up to `timeout_ns` for the process to exit; its exit status, or -1 (then it is killed).
int WaitExit(pid_t pid, std::int64_t timeout_ns) {
  core::MonotonicClock clock;
  const std::int64_t end = clock.NowNs() + timeout_ns;
  int status = 0;
  while (waitpid(pid, &status, WNOHANG) == 0) {
    if (clock.NowNs() > end) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      return -1;
    }
    clock.SleepUntil(clock.NowNs() + 10 * kMs);
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

bool HaveProgram(const char* name) {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path != nullptr ? path : "/usr/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    if (access((dir + "/" + name).c_str(), X_OK) == 0) return true;
  }
  return false;
}

#define ACE_REQUIRE_PROGRAM(name)                                                          \
  do {                                                                                     \
    if (!HaveProgram(name)) {                                                              \
      if (std::getenv("ACE_REQUIRE_VCAN") != nullptr) FAIL() << name << " is not on PATH"; \
      GTEST_SKIP() << name << " (can-utils) is not on PATH";                               \
    }                                                                                      \
  } while (false)

// Receivers the kernel has registered for all frames of `interface` (/proc/net/can/rcvlist_all):
// how the test knows candump has bound its socket before any frame is sent.
int AllFrameReceivers(const std::string& interface) {
  std::ifstream in("/proc/net/can/rcvlist_all");
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string first;
    if (words >> first && first == interface) ++n;
  }
  return n;
}

// One line of `candump -L`: "(1702915223.123456) vcan0 080#" (classic) or
// "(...) vcan0 201##1<data>" (CAN FD, flags nibble first).
struct DumpedFrame {
  std::int64_t stamp_us = 0;
  std::uint32_t id = 0;
  bool fd = false;
  std::vector<std::uint8_t> data;
};

bool ParseDumpLine(const std::string& line, const std::string& interface, DumpedFrame& out) {
  long long seconds = 0;
  long long micros = 0;
  char name[32] = {};
  char frame[300] = {};
  if (std::sscanf(line.c_str(), "(%lld.%lld) %31s %299s", &seconds, &micros, name, frame) != 4) {
    return false;
  }
  if (interface != name) return false;
  out.stamp_us = seconds * 1'000'000 + micros;
  const std::string text = frame;
  const std::size_t hash = text.find('#');
  if (hash == std::string::npos || hash == 0 || hash > 8) return false;
  out.id = static_cast<std::uint32_t>(std::stoul(text.substr(0, hash), nullptr, 16));
  std::size_t at = hash + 1;
  out.fd = at < text.size() && text[at] == '#';
  if (out.fd) at += 2;  // "##" and the flags nibble
  if (at > text.size() || (text.size() - at) % 2 != 0) return false;
  out.data.clear();
  for (; at < text.size(); at += 2) {
    out.data.push_back(static_cast<std::uint8_t>(std::stoul(text.substr(at, 2), nullptr, 16)));
  }
  return true;
}

std::int32_t Le32(const std::vector<std::uint8_t>& d, std::size_t at) {
  return static_cast<std::int32_t>(static_cast<std::uint32_t>(d[at]) | (d[at + 1] << 8) |
                                   (d[at + 2] << 16) |
                                   (static_cast<std::uint32_t>(d[at + 3]) << 24));
}

// CLOCK_REALTIME - CLOCK_MONOTONIC, read between two monotonic reads (the tightest of a few).
std::int64_t RealtimeMinusMonotonicNs() {
  std::int64_t best_width = INT64_MAX;
  std::int64_t offset = 0;
  for (int i = 0; i < 10; ++i) {
    timespec a{}, r{}, b{};
    clock_gettime(CLOCK_MONOTONIC, &a);
    clock_gettime(CLOCK_REALTIME, &r);
    clock_gettime(CLOCK_MONOTONIC, &b);
    auto ns = [](const timespec& t) { return std::int64_t{t.tv_sec} * 1'000'000'000 + t.tv_nsec; };
    if (ns(b) - ns(a) < best_width) {
      best_width = ns(b) - ns(a);
      offset = ns(r) - (ns(a) + ns(b)) / 2;
    }
  }
  return offset;
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

TEST(Cia402OverSocketCan, FourDrivesFollowTheMasterThroughTheKernel) {
  ACE_REQUIRE_VCAN();
  KernelBusRig rig(test::VcanName(), true, 4);
  double worst_error = 0.0;
  rig.Run(3000, {}, [&](int k) {
    if (rig.enabled_at() >= 0 && k > rig.enabled_at() + 500) {
      worst_error = std::max(
          worst_error, std::abs(rig.master().feedback(0).position - rig.setpoints()[0].position));
    }
  });
  io::Cia402Master& master = rig.master();
  ASSERT_GE(rig.enabled_at(), 0) << io::ToString(master.phase()) << ", "
                                 << io::ToString(master.fault().kind);
  EXPECT_LT(rig.enabled_at(), 500);
  EXPECT_EQ(master.phase(), io::Cia402Phase::kRunning);
  EXPECT_EQ(master.fault().kind, io::Cia402FaultKind::kNone);
  EXPECT_EQ(master.counters().unexpected_frames, 0u);
  EXPECT_EQ(master.counters().malformed_frames, 0u);
  // Every cycle that ran got every drive's TPDO in time (cycles a slow machine skips send no
  // SYNC, so they expect none).
  EXPECT_EQ(master.counters().missed_feedback, 0u);
  // One cycle of transport, 3 ms of drive delay and the dynamics' lag at 0.63 rad/s.
  EXPECT_LT(worst_error, 0.01);
  for (int i = 0; i < rig.drives(); ++i)
    EXPECT_EQ(rig.drive(i).state(), io::cia402::State::kOperationEnabled);
  EXPECT_EQ(rig.master_bus().counters().rx_overflows, 0u);
  std::printf("cycles run %lld, missed %lld, worst tracking error %.4f rad\n",
              static_cast<long long>(rig.cycles_run()), static_cast<long long>(rig.missed()),
              worst_error);
}

// candump, can-utils' own reader on its own socket, records the bus while the master runs; the
// record is then checked frame by frame against what the master was asked to send: every frame
// the rig's sockets sent is in it once (nothing lost, nothing extra), every SYNC is followed by
// one RPDO per drive with the commanded target and one TPDO per drive before the next SYNC, no
// SYNC is on the bus before its deadline and the SYNCs do not drift off the deadline grid.
TEST(Cia402OverSocketCan, CandumpRecordsEverySyncAndItsAnswers) {
  ACE_REQUIRE_VCAN();
  ACE_REQUIRE_PROGRAM("candump");
  const std::string interface = test::VcanName();
  KernelBusRig rig(interface, true, 4);

  const std::string dump_path = testing::TempDir() + "candump-" + std::to_string(getpid()) + ".log";
  const int receivers = AllFrameReceivers(interface);
  std::string problem;
  // -T: ends by itself after 3 s without a frame, so it has read everything when it exits;
  // -d: reports drops of its own socket; -r: a receive buffer that a slow guest cannot overrun.
  const pid_t candump =
      Spawn({"candump", "-L", "-d", "-T", "3000", "-r", "4194304", interface}, dump_path, problem);
  ASSERT_GT(candump, 0) << problem;
  core::MonotonicClock clock;
  for (int i = 0; i < 500 && AllFrameReceivers(interface) <= receivers; ++i)
    clock.SleepUntil(clock.NowNs() + 10 * kMs);
  ASSERT_GT(AllFrameReceivers(interface), receivers) << "candump never bound its socket";

  // What each cycle that sent a SYNC commanded: the target of each drive in counts.
  struct SyncCycle {
    int k = 0;
    std::int64_t deadline_ns = 0;
    std::vector<std::int32_t> targets;
    std::vector<bool> enabled;
  };
  std::vector<SyncCycle> syncs;
  std::uint64_t sent_before = 0;
  io::Cia402Phase phase_before = io::Cia402Phase::kBooting;
  const std::int64_t offset_before = RealtimeMinusMonotonicNs();
  rig.Run(
      3000,
      [&](int) {
        sent_before = rig.master_bus().counters().tx_frames;
        phase_before = rig.master().phase();
      },
      [&](int k) {
        const std::uint64_t sent = rig.master_bus().counters().tx_frames - sent_before;
        if (phase_before != io::Cia402Phase::kRunning || sent == 0) return;
        // SYNC and one RPDO per drive, and in some cycles the master's heartbeat after them.
        const std::uint64_t cyclic = 1u + static_cast<std::uint64_t>(rig.drives());
        ASSERT_TRUE(sent == cyclic || sent == cyclic + 1) << sent << " frames in cycle " << k;
        SyncCycle c;
        c.k = k;
        c.deadline_ns = rig.deadline_ns();
        for (int i = 0; i < rig.drives(); ++i) {
          const io::DriveFeedback& f = rig.master().feedback(static_cast<std::size_t>(i));
          const bool enabled = f.state == io::cia402::State::kOperationEnabled &&
                               rig.enabled_at() >= 0 && rig.enabled_at() < k;
          const double target =
              enabled ? rig.setpoints()[static_cast<std::size_t>(i)].position : f.position;
          c.targets.push_back(static_cast<std::int32_t>(std::lround(target * 1e5)));
          c.enabled.push_back(enabled);
        }
        syncs.push_back(std::move(c));
      });
  const std::int64_t offset_after = RealtimeMinusMonotonicNs();
  ASSERT_EQ(rig.master().fault().kind, io::Cia402FaultKind::kNone);
  ASSERT_GE(rig.enabled_at(), 0);
  ASSERT_EQ(WaitExit(candump, 30'000 * kMs), 0) << "candump did not end by itself";

  std::ifstream dump(dump_path);
  std::vector<DumpedFrame> frames;
  std::string line;
  while (std::getline(dump, line)) {
    DumpedFrame f;
    ASSERT_TRUE(ParseDumpLine(line, interface, f)) << "candump wrote: " << line;
    frames.push_back(std::move(f));
  }
  std::remove(dump_path.c_str());
  EXPECT_EQ(frames.size(), rig.frames_sent()) << "frames sent and frames candump saw differ";

  // Walk the record: from the first SYNC on, groups of SYNC, then RPDOs and TPDOs up to the
  // next SYNC; heartbeats (0x700 + node) may fall anywhere.
  std::size_t next_sync = 0;
  std::vector<double> periods_ms, rpdo_after_sync_us, tpdo_after_sync_us;
  std::vector<std::int64_t> sync_minus_deadline_us;
  std::int64_t last_sync_us = -1;
  std::vector<int> rpdos(static_cast<std::size_t>(rig.drives()), 0);
  std::vector<int> tpdos(static_cast<std::size_t>(rig.drives()), 0);
  auto close_group = [&](std::size_t group) {
    for (int i = 0; i < rig.drives(); ++i) {
      EXPECT_EQ(rpdos[static_cast<std::size_t>(i)], 1) << "SYNC " << group << ", drive " << i;
      EXPECT_EQ(tpdos[static_cast<std::size_t>(i)], 1) << "SYNC " << group << ", drive " << i;
    }
    std::fill(rpdos.begin(), rpdos.end(), 0);
    std::fill(tpdos.begin(), tpdos.end(), 0);
  };
  int compared_targets = 0;
  for (const DumpedFrame& f : frames) {
    if (f.id == io::canopen::kSyncId) {
      ASSERT_TRUE(f.data.empty());
      if (next_sync > 0) {
        close_group(next_sync - 1);
        const double period_ms = static_cast<double>(f.stamp_us - last_sync_us) / 1e3;
        periods_ms.push_back(period_ms);
      }
      ASSERT_LT(next_sync, syncs.size()) << "more SYNCs on the bus than the master sent";
      sync_minus_deadline_us.push_back(f.stamp_us - syncs[next_sync].deadline_ns / 1000);
      last_sync_us = f.stamp_us;
      ++next_sync;
      continue;
    }
    if (next_sync == 0) continue;  // start-up: NMT, boot-ups, SDOs
    const SyncCycle& cycle = syncs[next_sync - 1];
    const std::uint32_t node = f.id & 0x7F;
    if (f.id == io::canopen::kHeartbeatBase + rig.master().options().master_node) continue;
    if (node < 1 || node > static_cast<std::uint32_t>(rig.drives())) {
      ADD_FAILURE() << "frame " << std::hex << f.id << " from no drive";
      continue;
    }
    const std::size_t i = node - 1;
    const std::uint32_t function = f.id & 0x780;
    if (function == io::canopen::kRpdoBase[0]) {
      ASSERT_TRUE(f.fd);
      ASSERT_EQ(f.data.size(), 12u);  // 10 bytes used, sent as a 12-byte FD frame
      ++rpdos[i];
      rpdo_after_sync_us.push_back(static_cast<double>(f.stamp_us - last_sync_us));
      const auto controlword = static_cast<std::uint16_t>(f.data[0] | (f.data[1] << 8));
      if (cycle.enabled[i]) {
        EXPECT_EQ(controlword, io::cia402::kCwEnableOperation);
        EXPECT_EQ(Le32(f.data, 2), cycle.targets[i]) << "SYNC " << next_sync - 1 << ", drive " << i;
        ++compared_targets;
      }
    } else if (function == io::canopen::kTpdoBase[0]) {
      ASSERT_TRUE(f.fd);
      EXPECT_EQ(rpdos[i], 1) << "a TPDO before its RPDO";
      ++tpdos[i];
      tpdo_after_sync_us.push_back(static_cast<double>(f.stamp_us - last_sync_us));
    } else if (function != io::canopen::kHeartbeatBase) {
      ADD_FAILURE() << "unexpected frame " << std::hex << f.id << " while running";
    }
  }
  close_group(next_sync - 1);
  EXPECT_EQ(next_sync, syncs.size()) << "SYNCs the master sent and candump saw differ";
  EXPECT_GT(compared_targets, 1000);
  // Timing from candump's own stamps (CLOCK_REALTIME) against the master's deadlines
  // (CLOCK_MONOTONIC, moved by the clocks' offset measured around the run): no SYNC is on the
  // bus before its deadline (a skipped deadline is skipped, not caught up early), and, the grid
  // being absolute, lateness does not accumulate: the last tenth of the run is about as late as
  // the first (1 ms, and whatever NTP moved the offset by during the run).
  const double offset_drift_us = std::abs(static_cast<double>(offset_after - offset_before)) / 1e3;
  ASSERT_GE(sync_minus_deadline_us.size(), 100u);
  std::vector<double> lateness_us;
  for (const std::int64_t d : sync_minus_deadline_us)
    lateness_us.push_back(static_cast<double>(d) - static_cast<double>(offset_before) / 1e3);
  EXPECT_GT(*std::min_element(lateness_us.begin(), lateness_us.end()), -(20.0 + offset_drift_us))
      << "a SYNC before its deadline";
  const std::size_t tenth = lateness_us.size() / 10;
  const double early = Percentile({lateness_us.begin(), lateness_us.begin() + tenth}, 0.5);
  const double late = Percentile({lateness_us.end() - tenth, lateness_us.end()}, 0.5);
  const double span_s =
      static_cast<double>(syncs.back().deadline_ns - syncs.front().deadline_ns) * 1e-9;
  EXPECT_LT(std::abs(late - early), 1000.0 + offset_drift_us)
      << "the SYNCs drift off the deadline grid: " << early << " us late at first, " << late
      << " us at the end";
  std::printf(
      "candump: %zu frames, %zu SYNCs over %.1f s; SYNC period ms median %.3f p99 %.3f max %.3f; "
      "SYNC lateness us p50 %.0f p99 %.0f, first/last tenth %.0f/%.0f; after SYNC, RPDO us median "
      "%.0f p99 %.0f, "
      "TPDO us median %.0f p99 %.0f\n",
      frames.size(), next_sync, span_s, Percentile(periods_ms, 0.5), Percentile(periods_ms, 0.99),
      Percentile(periods_ms, 1.0), Percentile(lateness_us, 0.5), Percentile(lateness_us, 0.99),
      early, late, Percentile(rpdo_after_sync_us, 0.5), Percentile(rpdo_after_sync_us, 0.99),
      Percentile(tpdo_after_sync_us, 0.5), Percentile(tpdo_after_sync_us, 0.99));
}

// cansend, as a foreign node would: frames with the drives' identifiers but the wrong shape are
// counted as malformed and change nothing; an EMCY with an error code stops every drive with
// quick stop and then disables them, and the master reports which drive and which code.
TEST(Cia402OverSocketCan, FramesFromCansendAreCountedOrStopTheDrives) {
  ACE_REQUIRE_VCAN();
  ACE_REQUIRE_PROGRAM("cansend");
  const std::string interface = test::VcanName();
  KernelBusRig rig(interface, true, 4);
  const std::vector<std::vector<std::string>> injections = {
      {"cansend", interface, "181#0000"},  // TPDO1 of drive 1 as a classic frame on an FD bus
      {"cansend", interface, "182##100"},  // TPDO of drive 2, 1 byte instead of 10
      {"cansend", interface, "083#0010"},  // EMCY of drive 3, 2 bytes instead of 8
      {"cansend", interface, "081#0010010000000000"},  // EMCY of drive 1: 1000h generic error
  };
  std::size_t next = 0;
  pid_t running = -1;
  int exited_at = -1;  // the cycle the last cansend was seen to have exited
  std::string problem;
  std::uint64_t malformed_before_emcy = 0;
  bool faulted_before_emcy = false;
  rig.Run(2500, {}, [&](int k) {
    if (rig.enabled_at() < 0 || k < rig.enabled_at() + 200) return;
    if (running > 0) {
      int status = 0;
      if (waitpid(running, &status, WNOHANG) == 0) return;
      EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "cansend failed";
      running = -1;
      exited_at = k;
    }
    if (next >= injections.size()) return;
    if (next == injections.size() - 1) {
      // cansend's exit says the frame is on the bus, not that the master has read it: before
      // the EMCY, the malformed frames are given until they are all counted (or 100 cycles).
      if (rig.master().counters().malformed_frames < 3 && k < exited_at + 100) return;
      malformed_before_emcy = rig.master().counters().malformed_frames;
      faulted_before_emcy = rig.master().fault().kind != io::Cia402FaultKind::kNone;
    }
    running = Spawn(injections[next++], "", problem);
    ASSERT_GT(running, 0) << problem;
  });
  if (running > 0) WaitExit(running, 5'000 * kMs);
  ASSERT_EQ(next, injections.size()) << "not every frame was injected";
  EXPECT_EQ(malformed_before_emcy, 3u);
  EXPECT_FALSE(faulted_before_emcy) << "a malformed frame stopped the drives";
  const io::Cia402Fault& fault = rig.master().fault();
  EXPECT_EQ(fault.kind, io::Cia402FaultKind::kEmergency) << io::ToString(fault.kind);
  EXPECT_EQ(fault.drive, 0);
  EXPECT_EQ(fault.code, 0x1000u);
  EXPECT_EQ(rig.master().phase(), io::Cia402Phase::kRunning);  // a drive fault keeps the bus up
  EXPECT_EQ(rig.master().counters().emergencies, 1u);
  for (int i = 0; i < rig.drives(); ++i) {
    EXPECT_EQ(rig.drive(i).state(), io::cia402::State::kSwitchOnDisabled) << "drive " << i;
  }
}

// vcan2 of tools/can_vm.sh passes 64 kbit/s: the cyclic traffic soon fills its transmit
// queue, and the write that is refused with ENOBUFS is a bus fault, not a wait.
TEST(Cia402OverSocketCan, AFullTransmitQueueIsABusFault) {
  ACE_REQUIRE_CAN_INTERFACE(test::SlowVcanName());
  KernelBusRig rig(test::SlowVcanName(), false, 1);
  rig.Run(1500);
  const io::Cia402Fault& fault = rig.master().fault();
  EXPECT_EQ(rig.master().phase(), io::Cia402Phase::kFault);
  EXPECT_EQ(fault.kind, io::Cia402FaultKind::kBusError) << io::ToString(fault.kind);
  EXPECT_EQ(fault.code, static_cast<std::uint32_t>(io::CanStatus::kQueueFull));
  EXPECT_GE(rig.master_bus().counters().tx_queue_full, 1u);
  EXPECT_GE(rig.master().counters().write_failures, 1u);
}

// The interface goes down under the running master (ip link set vcan1 down) and comes back: the
// first refused write is a bus fault; once frames flow again the master does not resume but
// brings the drives, which held their last target meanwhile, to quick stop and disables them.
TEST(Cia402OverSocketCan, AnInterfaceGoingDownUnderTheMasterStopsTheDrives) {
  ACE_REQUIRE_CAN_INTERFACE(test::ClassicVcanName());
  KernelBusRig rig(test::ClassicVcanName(), false, 1);
  int down_at = -1;
  int up_at = -1;
  io::Cia402FaultKind fault_while_down = io::Cia402FaultKind::kNone;
  rig.Run(2000, {}, [&](int k) {
    if (down_at < 0 && rig.enabled_at() >= 0 && k > rig.enabled_at() + 200) {
      ASSERT_EQ(test::SetInterfaceUp(test::ClassicVcanName(), false), "");
      down_at = k;
    } else if (down_at >= 0 && up_at < 0 && k > down_at + 100) {
      fault_while_down = rig.master().fault().kind;
      ASSERT_EQ(test::SetInterfaceUp(test::ClassicVcanName(), true), "");
      up_at = k;
    }
  });
  ASSERT_EQ(test::SetInterfaceUp(test::ClassicVcanName(), true), "");
  ASSERT_GE(up_at, 0);
  EXPECT_EQ(fault_while_down, io::Cia402FaultKind::kBusError);
  const io::Cia402Fault& fault = rig.master().fault();
  EXPECT_EQ(fault.kind, io::Cia402FaultKind::kBusError);
  EXPECT_EQ(fault.code, static_cast<std::uint32_t>(io::CanStatus::kDown));
  EXPECT_EQ(rig.master().phase(), io::Cia402Phase::kFault);
  for (int i = 0; i < rig.drives(); ++i) {
    EXPECT_EQ(rig.drive(i).state(), io::cia402::State::kSwitchOnDisabled) << "drive " << i;
  }
}

// Bus-off reported by the controller (injected as its driver would) under the running master: a
// bus fault, and nothing more is sent, not even the quick stop (the drives' heartbeat consumer
// stops them: docs/can.md).
TEST(Cia402OverSocketCan, BusOffFromTheControllerIsABusFault) {
  ACE_REQUIRE_CAN_INTERFACE(test::ClassicVcanName());
  KernelBusRig rig(test::ClassicVcanName(), false, 1);
  std::uint64_t sent_at_bus_off = 0;
  rig.Run(1500, {}, [&](int k) {
    if (sent_at_bus_off == 0 && rig.enabled_at() >= 0 && k > rig.enabled_at() + 100) {
      ASSERT_EQ(test::InjectErrorFrame(test::ClassicVcanName(), CAN_ERR_BUSOFF), "");
      sent_at_bus_off = rig.master_bus().counters().tx_frames;
    }
  });
  ASSERT_GT(sent_at_bus_off, 0u);
  EXPECT_EQ(rig.master().phase(), io::Cia402Phase::kFault);
  EXPECT_EQ(rig.master().fault().kind, io::Cia402FaultKind::kBusOff);
  EXPECT_EQ(rig.master_bus().state(), io::CanBusState::kBusOff);
  // At most the cycle that was under way when the report arrived sent anything after it.
  EXPECT_LE(rig.master_bus().counters().tx_frames, sent_at_bus_off + 3);
}

}  // namespace
}  // namespace ace::sim
