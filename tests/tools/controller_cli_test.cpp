// ace-controller as systemd (or a user) runs it: in sim mode it arms, holds, stops by itself or on
// SIGTERM with a controlled stop and the drives disabled, and leaves a log of every cycle; killed
// with SIGKILL it leaves a log readable to its last chunk; configuration errors exit with 2.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <GazeState.h>
#include <RobotState.h>
#include <TriangulatedBall.h>
#include <arpa/inet.h>
#include <netinet/in.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <map>
#include <memory>
#include <numeric>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "ace/io/mcap_reader.hpp"
#include "ace/msgs/cdr.hpp"
#include "ace/spin/gcs_link.hpp"
#include "source_tree.hpp"
#include "test_scale.hpp"
#include "tool_runner.hpp"
#include "unix_socket.hpp"

extern char** environ;

namespace ace::test {
namespace {

// The sanitizer build (test_scale.hpp) cannot run the perception, nor render the court's rig, in
// real time: there the tests through them check what does not depend on keeping up.
constexpr bool kRealTime = kSweepDivisor == 1;

// The source tree's data files as --set options: for a shell line, and as argv words.
struct DataOptions {
  std::string text;
  std::vector<std::string> args;
};
DataOptions SourceTreeOptions() {
  DataOptions o;
  for (const std::string& assignment : SourceTreeDataPaths()) {
    o.text += "--set " + assignment + " ";
    o.args.insert(o.args.end(), {"--set", assignment});
  }
  return o;
}

// Three GCS units' receivers on loopback, on free ports (`ports` as daemon.gcs.ports takes
// them), counting the commands they take. While a controller runs they are drained on their own
// thread (a second of 500 datagrams would overflow a socket's buffer); the counts are read once
// it has stopped, after a last pass.
class GcsUnits {
 public:
  GcsUnits() {
    for (std::uint8_t k = 0; k < 3; ++k) {
      receivers.push_back(std::make_unique<spin::GcsCommandReceiver>("127.0.0.1", 0, k));
      ports += (k == 0 ? "" : ",") + std::to_string(receivers.back()->port());
    }
  }
  ~GcsUnits() { StopDraining(); }

  void ReceiveWaiting() {
    for (std::size_t k = 0; k < receivers.size(); ++k) {
      receivers[k]->Receive([&](const spin::GcsCommandDatagram& c) {
        ++received[k];
        tracking[k] += c.tracking;
      });
    }
  }
  void StartDraining() {
    drain_ = std::thread([this] {
      for (bool last = false; !last;) {
        last = stop_.load();
        ReceiveWaiting();
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    });
  }
  void StopDraining() {
    stop_ = true;
    if (drain_.joinable()) drain_.join();
  }
  std::uint64_t total(const std::vector<std::uint64_t>& counts) const {
    return std::accumulate(counts.begin(), counts.end(), std::uint64_t{0});
  }

  std::vector<std::unique_ptr<spin::GcsCommandReceiver>> receivers;
  std::string ports;
  std::vector<std::uint64_t> received = std::vector<std::uint64_t>(3, 0);
  std::vector<std::uint64_t> tracking = std::vector<std::uint64_t>(3, 0);

 private:
  std::atomic<bool> stop_{false};
  std::thread drain_;
};

// The robot states a log holds, in order.
std::vector<msgs::RobotState> RobotStates(const std::filesystem::path& path,
                                          io::McapReadReport* report = nullptr) {
  io::McapReader reader(path);
  std::vector<msgs::RobotState> states;
  reader.ReadMessages(
      [&](const io::McapMessage& m) {
        msgs::RobotState s;
        if (msgs::DecodeCdr(m.data, s)) states.push_back(s);
      },
      "/robot/state");
  if (report != nullptr) *report = reader.report();
  return states;
}

// A running binary of ours with its stdout and stderr going to files.
class Process {
 public:
  Process(const std::string& binary, const std::vector<std::string>& args) {
    const std::string stem = TestDir() / ("process_" + std::to_string(counter_++));
    out_ = stem + ".out";
    err_ = stem + ".err";
    const std::string path = std::string(ACE_BINARY_DIR) + "/bin/" + binary;
    std::vector<std::string> argv_text{path};
    argv_text.insert(argv_text.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : argv_text)
      argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, err_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    EXPECT_EQ(posix_spawn(&pid_, path.c_str(), &actions, nullptr, argv.data(), environ), 0);
    posix_spawn_file_actions_destroy(&actions);
  }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;
  ~Process() {
    if (pid_ > 0 && !reaped_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  // Waits until stderr contains `text`; false after `seconds`.
  bool WaitFor(const std::string& text, double seconds) const {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
      if (ReadText(err_).find(text) != std::string::npos) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }
  void Signal(int signal) const { kill(pid_, signal); }
  // The exit status, or -1 if it did not exit within `seconds` (or was killed by a signal).
  int Wait(double seconds) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        reaped_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return -1;
  }
  std::string out() const { return ReadText(out_); }
  std::string err() const { return ReadText(err_); }

 private:
  static inline int counter_ = 0;
  std::string out_;
  std::string err_;
  pid_t pid_ = -1;
  bool reaped_ = false;
};

// A running ace-controller.
class Controller : public Process {
 public:
  explicit Controller(const std::vector<std::string>& args) : Process("ace-controller", args) {}
};

void ExpectStoppedUnderControl(const std::vector<msgs::RobotState>& states) {
  ASSERT_FALSE(states.empty());
  // Every cycle is there, in order, without a gap the log could not explain: cycles skipped
  // by an overrun are counted by the controller and show as a jump in the cycle index.
  for (std::size_t k = 1; k < states.size(); ++k) {
    ASSERT_GT(states[k].cycle(), states[k - 1].cycle());
  }
  bool armed = false;
  for (const auto& s : states)
    armed = armed || s.motion() == 2;
  EXPECT_TRUE(armed);
  const msgs::RobotState& last = states.back();
  EXPECT_EQ(last.motion(), 0) << "the last state is disarmed";
  ASSERT_EQ(last.drive_state().size(), 8u);
  for (const std::uint8_t d : last.drive_state())
    EXPECT_EQ(d, 1) << "switch on disabled";
}

TEST(ControllerCli, RunsInSimForItsDurationAndStopsUnderControl) {
  const auto log = TestDir() / "controller_duration.mcap";
  const ToolResult r = RunBinary(
      "ace-controller",
      "--duration 1.5 --arm --set daemon.telemetry.enabled=false --record " + log.string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("cycles"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("wake-up latency p50"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("ready: 2 CAN bus(es) configured, 8 joints"), std::string::npos) << r.err;
  io::McapReadReport report;
  const auto states = RobotStates(log, &report);
  EXPECT_TRUE(report.summary_valid);
  // 1.5 s of 1 kHz deadlines, less start-up: each either run or counted as missed. Without
  // real-time priority a loaded machine misses some (1260 of 1500 were run once while other
  // tests loaded both cores), so the run ones are not asserted alone; every run cycle has its
  // recorded state.
  std::size_t cycles = 0, missed = 0;
  ASSERT_EQ(std::sscanf(r.out.c_str(), "ace-controller: %zu cycles, %zu missed", &cycles, &missed),
            2)
      << r.out;
  EXPECT_GT(cycles + missed, 1400u);
  EXPECT_GE(states.size() + 5, cycles);
  ExpectStoppedUnderControl(states);
}

TEST(ControllerCli, SigtermBringsTheRobotToAControlledStop) {
  const auto log = TestDir() / "controller_sigterm.mcap";
  Controller controller(
      {"--arm", "--record", log.string(), "--set", "daemon.telemetry.enabled=false"});
  ASSERT_TRUE(controller.WaitFor("motion: armed", 20)) << controller.err();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  controller.Signal(SIGTERM);
  EXPECT_EQ(controller.Wait(20), 0) << controller.err();
  EXPECT_NE(controller.err().find("stopping (SIGTERM)"), std::string::npos);
  io::McapReadReport report;
  const auto states = RobotStates(log, &report);
  EXPECT_TRUE(report.summary_valid);
  ExpectStoppedUnderControl(states);
}

TEST(ControllerCli, AKilledControllerLeavesALogReadableToItsLastChunk) {
  const auto log = TestDir() / "controller_killed.mcap";
  // Small chunks, so that a second of running closes several.
  Controller controller({"--arm", "--record", log.string(), "--set", "log.chunk_size=16384",
                         "--set", "daemon.telemetry.enabled=false"});
  ASSERT_TRUE(controller.WaitFor("motion: armed", 20)) << controller.err();
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  controller.Signal(SIGKILL);
  EXPECT_EQ(controller.Wait(20), -1);
  io::McapReadReport report;
  const auto states = RobotStates(log, &report);
  EXPECT_FALSE(report.summary_valid);
  EXPECT_TRUE(report.truncated);
  EXPECT_EQ(report.chunks_corrupt, 0u);
  EXPECT_GT(report.chunks_read, 2u);
  EXPECT_GT(states.size(), 200u);
  for (std::size_t k = 1; k < states.size(); ++k)
    ASSERT_GT(states[k].cycle(), states[k - 1].cycle());
}

TEST(ControllerCli, TelemetryAndCommandsOverDds) {
  const std::string domain = std::to_string(150 + ::getpid() % 80);
  Controller controller({"--arm", "--set", "daemon.telemetry.domain=" + domain});
  ASSERT_TRUE(controller.WaitFor("motion: armed", 20)) << controller.err();
  const ToolResult echo = RunTool("dds echo /robot/state --count 2 --domain " + domain);
  ASSERT_EQ(echo.status, 0) << echo.out << echo.err;
  EXPECT_NE(echo.out.find("\"topic\":\"/robot/state\""), std::string::npos) << echo.out;
  EXPECT_NE(echo.out.find("\"motion\":2"), std::string::npos) << echo.out;
  const ToolResult diagnostics = RunTool("dds echo /diagnostics/can --count 1 --domain " + domain);
  EXPECT_EQ(diagnostics.status, 0);
  EXPECT_NE(diagnostics.out.find("\"name\":\"can0\""), std::string::npos) << diagnostics.out;
  // Arming an armed robot is refused, with the reason; disarming is obeyed.
  const ToolResult arm = RunTool("dds send-command arm --domain " + domain);
  EXPECT_EQ(arm.status, 1) << arm.out;
  EXPECT_NE(arm.out.find("\"accepted\":false"), std::string::npos) << arm.out;
  const ToolResult disarm = RunTool("dds send-command disarm --domain " + domain);
  EXPECT_EQ(disarm.status, 0) << disarm.out;
  EXPECT_TRUE(controller.WaitFor("motion: disarmed", 10)) << controller.err();
  controller.Signal(SIGTERM);
  EXPECT_EQ(controller.Wait(20), 0) << controller.err();
  // Nobody in an empty domain: a clear answer, not a hang.
  const ToolResult nobody = RunTool("dds send-command stop --timeout 1 --domain 231");
  EXPECT_EQ(nobody.status, 1);
  EXPECT_NE(nobody.out.find("no ace-controller"), std::string::npos) << nobody.out;
}

TEST(ControllerCli, TellsTheServiceManagerReadyWatchdogAndStopping) {
  // A unix datagram socket standing in for systemd's, named by NOTIFY_SOCKET as systemd does.
  const std::string path = (TestDir() / "notify.sock").string();
  const int fd = BindUnixDatagramSocket(path);
  ASSERT_GE(fd, 0) << path;
  // Read while it runs: a unix datagram socket queues only net.unix.max_dgram_qlen (10)
  // messages, and sd_notify then blocks, as it would against a service manager that stopped
  // reading (the supervisor thread, never the CAN thread).
  std::vector<std::string> messages;
  std::atomic<bool> done{false};
  std::thread reader([&] {
    char buffer[256];
    while (!done.load()) {
      const ssize_t n = recv(fd, buffer, sizeof(buffer), MSG_DONTWAIT);
      if (n > 0) {
        messages.emplace_back(buffer, static_cast<std::size_t>(n));
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    }
  });
  const ToolResult run =
      RunBinary("ace-controller", "--duration 1 --set daemon.telemetry.enabled=false",
                std::string(), "NOTIFY_SOCKET=" + path);
  done.store(true);
  reader.join();
  ASSERT_EQ(run.status, 0) << run.err;
  close(fd);
  std::filesystem::remove(path);
  ASSERT_FALSE(messages.empty());
  // READY=1 once the buses are configured, STOPPING=1 once the stop begins, WATCHDOG=1 between.
  const auto count = [&](const std::string& m) {
    return std::count(messages.begin(), messages.end(), m);
  };
  EXPECT_EQ(count("READY=1"), 1);
  EXPECT_EQ(count("STOPPING=1"), 1);
  // Every supervisor period (20 ms) with fresh heartbeats: about 50 in a second of running.
  EXPECT_GT(count("WATCHDOG=1"), 20);
  const auto ready = std::find(messages.begin(), messages.end(), "READY=1");
  const auto stopping = std::find(messages.begin(), messages.end(), "STOPPING=1");
  EXPECT_LT(ready - messages.begin(), stopping - messages.begin());
}

// Replay mode and `ace-tool replay diff` as a user runs them: the same log twice gives the same
// output, which the diff confirms (exit 0); another perception setting differs, and the diff says
// where (exit 1).
TEST(ControllerCli, ReplaysALogTheSameEveryTimeAndTheDiffSaysWhereNot) {
  const std::string data = SourceTreeOptions().text;
  const auto log = TestDir() / "replay_in.mcap";
  const ToolResult sim =
      RunTool(data + "sim run --shots 1 --robot hold --render cameras --out " + log.string());
  ASSERT_EQ(sim.status, 0) << sim.err;
  std::vector<std::filesystem::path> outs;
  for (const std::string extra : {"", "", "--set perception.pipeline.gate=5.0 "}) {
    outs.push_back(TestDir() / ("replay_out_" + std::to_string(outs.size()) + ".mcap"));
    const ToolResult r =
        RunBinary("ace-controller", data + extra + "--mode replay --log " + log.string() +
                                        " --record " + outs.back().string());
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.out.find("tracked states"), std::string::npos) << r.out;
  }
  const ToolResult same = RunTool("replay diff " + outs[0].string() + " " + outs[1].string());
  EXPECT_EQ(same.status, 0) << same.out;
  EXPECT_TRUE(nlohmann::json::parse(same.out)["identical"].get<bool>());
  const ToolResult other = RunTool("replay diff " + outs[0].string() + " " + outs[2].string());
  EXPECT_EQ(other.status, 1) << other.out;
  const nlohmann::json d = nlohmann::json::parse(other.out);
  EXPECT_NE(d["first_difference"].get<std::string>().find("/perception/"), std::string::npos)
      << other.out;
  EXPECT_TRUE(d.contains("a") && d.contains("b"));
  // Leaving the perception topics out, the rest (the CAN cycle) is the same.
  const ToolResult rest = RunTool("replay diff " + outs[0].string() + " " + outs[2].string() +
                                  " --ignore /perception/ball_3d --ignore /perception/ball_state");
  EXPECT_EQ(rest.status, 0) << rest.out;
}

// The perception thread in sim mode, fed over real UDP: thirty frames' mask datagrams come out
// as recorded /perception/ball_3d points, the same frames and (within 1 cm: without the earlier
// frames' track, the candidates may be chosen otherwise) the same positions as the offline
// replay of the whole log gives; the tracked ball goes out on DDS as they come; and the
// recorded log replays to the same points and states.
TEST(ControllerCli, ThePerceptionThreadTurnsUdpMasksIntoRecordedPoints) {
  const DataOptions options = SourceTreeOptions();
  const std::string& data = options.text;
  const std::vector<std::string>& data_args = options.args;
  const auto log = TestDir() / "udp_in.mcap";
  const auto offline = TestDir() / "udp_offline.mcap";
  const auto recorded = TestDir() / "udp_recorded.mcap";
  ASSERT_EQ(RunTool(data + "sim run --shots 1 --robot hold --render cameras --out " + log.string())
                .status,
            0);
  ASSERT_EQ(RunTool(data + "replay perception --log " + log.string() + " --out " + offline.string())
                .status,
            0);
  std::map<std::uint64_t, std::array<double, 3>> expected;
  {
    io::McapReader reader(offline);
    reader.ReadMessages(
        [&](const io::McapMessage& m) {
          msgs::TriangulatedBall b;
          if (expected.size() < 30 && msgs::DecodeCdr(m.data, b))
            expected[b.trigger_index()] = b.p();
        },
        "/perception/ball_3d");
  }
  ASSERT_EQ(expected.size(), 30u);
  std::map<std::uint64_t, std::vector<std::vector<std::byte>>> datagrams;  // by trigger
  {
    io::McapReader reader(log);
    reader.ReadMessages([&](const io::McapMessage& m) {
      if (m.channel->message_encoding != "ace.mask.v1" || m.data.size() < 16) return;
      std::uint64_t trigger = 0;
      for (int i = 0; i < 8; ++i)
        trigger |= static_cast<std::uint64_t>(m.data[8 + i]) << (8 * i);
      if (expected.count(trigger)) datagrams[trigger].emplace_back(m.data.begin(), m.data.end());
    });
  }

  // Domains 100-149, apart from the other DDS tests' (20-99, 150-229), which may run at the
  // same time with the same topics.
  const std::string ball_domain = std::to_string(100 + ::getpid() % 50);
  std::vector<std::string> args = data_args;
  args.insert(args.end(),
              {"--set", "daemon.perception.ports=[0]", "--set", "perception.pipeline.deadline=1.0",
               "--set", "daemon.telemetry.domain=" + ball_domain, "--record", recorded.string(),
               "--duration", "60"});
  Controller controller(args);
  ASSERT_TRUE(controller.WaitFor("port(s) ", 30)) << controller.err();
  const std::string err = controller.err();
  const int port = std::stoi(err.substr(err.find("port(s) ") + 8));
  // Best effort has no history for late joiners: send once the echo has matched the daemon's
  // writer and the writer's side of the discovery has had a second to finish too, and a frame
  // every 50 ms rather than every 5 (the tracker goes by the exposure times).
  Process echo("ace-tool", {"dds", "echo", "/perception/ball_state", "--count", "1", "--timeout",
                            "30", "--domain", ball_domain});
  ASSERT_TRUE(echo.WaitFor("matched", 60)) << echo.err();
  std::this_thread::sleep_for(std::chrono::seconds(1));
  const int sender = socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(sender, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<std::uint16_t>(port));
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  for (const auto& [trigger, frame] : datagrams) {
    for (const auto& d : frame) {
      ASSERT_EQ(
          sendto(sender, d.data(), d.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof(to)),
          static_cast<ssize_t>(d.size()));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  close(sender);
  ASSERT_EQ(echo.Wait(60), 0) << echo.out() << echo.err();
  controller.Signal(SIGTERM);
  ASSERT_EQ(controller.Wait(60), 0) << controller.err();
  const nlohmann::json ball = nlohmann::json::parse(echo.out())["message"];
  EXPECT_TRUE(expected.count(ball["trigger_index"].get<std::uint64_t>())) << echo.out();

  std::map<std::uint64_t, std::array<double, 3>> got;
  io::McapReader reader(recorded);
  reader.ReadMessages(
      [&](const io::McapMessage& m) {
        msgs::TriangulatedBall b;
        ASSERT_TRUE(msgs::DecodeCdr(m.data, b));
        got[b.trigger_index()] = b.p();
      },
      "/perception/ball_3d");
  ASSERT_EQ(got.size(), expected.size());
  for (const auto& [trigger, p] : expected) {
    ASSERT_TRUE(got.count(trigger)) << "trigger " << trigger;
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(got[trigger][i], p[i], 0.01) << "trigger " << trigger;
  }

  // The log holds every datagram as it arrived, so the session replays (with the same
  // configuration: the frame deadline decides which datagrams a frame gets): the replay's points
  // and states are the live run's, byte for byte.
  std::size_t sent = 0;
  for (const auto& [trigger, frame] : datagrams)
    sent += frame.size();
  const auto replayed = TestDir() / "udp_replayed.mcap";
  ASSERT_EQ(RunBinary("ace-controller", data +
                                            "--mode replay --set perception.pipeline.deadline=1.0 "
                                            "--log " +
                                            recorded.string() + " --record " + replayed.string())
                .status,
            0);
  std::map<std::string, std::vector<std::vector<std::byte>>> live, replay;
  std::size_t recorded_datagrams = 0;
  io::McapReader(recorded).ReadMessages([&](const io::McapMessage& m) {
    if (m.channel->topic.rfind("/camera/", 0) == 0) ++recorded_datagrams;
    if (m.channel->topic.rfind("/perception/", 0) == 0)
      live[m.channel->topic].emplace_back(m.data.begin(), m.data.end());
  });
  io::McapReader(replayed).ReadMessages([&](const io::McapMessage& m) {
    if (m.channel->topic.rfind("/perception/", 0) == 0)
      replay[m.channel->topic].emplace_back(m.data.begin(), m.data.end());
  });
  EXPECT_EQ(recorded_datagrams, sent);
  ASSERT_EQ(live["/perception/ball_3d"].size(), 30u);
  EXPECT_TRUE(live["/perception/ball_3d"] == replay["/perception/ball_3d"]);
  EXPECT_FALSE(live["/perception/ball_state"].empty());
  EXPECT_TRUE(live["/perception/ball_state"] == replay["/perception/ball_state"]);
}

// The gcs thread in sim mode, over real UDP: each of the three units' receivers gets the
// commands at gcs.rate_hz in sequence, none damaged or lost; without a track they look at the
// home point; every command sent is in the log as /gcs/<k>/state.
TEST(ControllerCli, TheGcsThreadSendsEveryUnitItsCommandsAndRecordsThem) {
  GcsUnits gcs;
  const auto& units = gcs.receivers;
  const std::string& ports = gcs.ports;
  const std::vector<std::uint64_t>& received = gcs.received;
  const std::vector<std::uint64_t>& tracking = gcs.tracking;
  gcs.StartDraining();
  const auto log = TestDir() / "controller_gcs.mcap";
  const ToolResult r = RunBinary("ace-controller",
                                 "--duration 1 --set daemon.telemetry.enabled=false "
                                 "--set daemon.gcs.ports=[" +
                                     ports + "] --record " + log.string());
  gcs.StopDraining();
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("gcs: commands at 500 Hz to UDP 127.0.0.1 port(s) " +
                       ports.substr(0, ports.find(','))),
            std::string::npos)
      << r.err;
  std::size_t commands = 0;
  const std::size_t at = r.out.find(" gcs commands");
  ASSERT_NE(at, std::string::npos) << r.out;
  commands = std::stoul(r.out.substr(r.out.rfind(' ', at - 1) + 1));
  std::map<std::string, std::size_t> recorded;
  io::McapReader reader(log);
  reader.ReadMessages([&](const io::McapMessage& m) {
    if (m.channel->topic.rfind("/gcs/", 0) != 0) return;
    msgs::GazeState g;
    ASSERT_TRUE(msgs::DecodeCdr(m.data, g));
    EXPECT_FALSE(g.tracking());
    ++recorded[m.channel->topic];
  });
  std::size_t recorded_total = 0;
  for (std::size_t k = 0; k < units.size(); ++k) {
    const spin::GcsCommandReceiver& u = *units[k];
    // A second at 500 Hz, less start-up; without real-time priority a loaded machine may miss
    // a few deadlines (counted by the timer, not sent).
    EXPECT_GT(received[k], 400u) << "unit " << k;
    EXPECT_EQ(tracking[k], 0u) << "unit " << k;
    EXPECT_EQ(u.sequence().lost(), 0u) << "unit " << k;
    EXPECT_EQ(u.sequence().stale(), 0u) << "unit " << k;
    for (int e = 1; e < spin::kGcsLinkErrorCount; ++e)
      EXPECT_EQ(u.errors(static_cast<spin::GcsLinkError>(e)), 0u) << "unit " << k;
    EXPECT_EQ(u.wrong_unit(), 0u);
    EXPECT_EQ(recorded["/gcs/" + std::to_string(k) + "/state"], received[k]) << "unit " << k;
    recorded_total += recorded["/gcs/" + std::to_string(k) + "/state"];
  }
  EXPECT_EQ(recorded_total, commands);
}

// The perception thread's track reaches the gcs thread: the first 0.4 s of a simulated shot's
// mask datagrams, sent in real time with their exposure times moved onto the controller's clock
// (CLOCK_MONOTONIC, as the cameras' trigger clock will be), turn the units from the home point to
// following the ball.
TEST(ControllerCli, TheGcsThreadFollowsThePerceptionsTrack) {
  const DataOptions options = SourceTreeOptions();
  const std::string& data = options.text;
  std::vector<std::string> args = options.args;
  const auto log = TestDir() / "gcs_masks.mcap";
  ASSERT_EQ(RunTool(data + "sim run --shots 1 --robot hold --render cameras --out " + log.string())
                .status,
            0);
  std::map<std::uint64_t, std::vector<std::vector<std::uint8_t>>> frames;  // by trigger
  {
    io::McapReader reader(log);
    reader.ReadMessages([&](const io::McapMessage& m) {
      if (m.channel->message_encoding != "ace.mask.v1" || m.data.size() < 40) return;
      std::vector<std::uint8_t> d(m.data.size());
      std::memcpy(d.data(), m.data.data(), d.size());
      std::uint64_t trigger = 0;
      std::memcpy(&trigger, d.data() + 8, 8);  // little-endian, as this machine
      frames[trigger].push_back(std::move(d));
    });
  }
  ASSERT_GT(frames.size(), 80u);

  GcsUnits gcs;
  const std::string& ports = gcs.ports;
  args.insert(args.end(),
              {"--set", "daemon.perception.ports=[0]", "--set", "daemon.gcs.ports=[" + ports + "]",
               "--set", "daemon.telemetry.enabled=false", "--duration", "60"});
  Controller controller(args);
  ASSERT_TRUE(controller.WaitFor("mask datagrams on UDP 0.0.0.0 port(s) ", 30)) << controller.err();
  const std::string err = controller.err();
  const int port = std::stoi(err.substr(err.find("port(s) ") + 8));
  const int sender = socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(sender, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<std::uint16_t>(port));
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const auto monotonic_ns = [] {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
  };
  std::int64_t first_exposure = 0;
  std::memcpy(&first_exposure, frames.begin()->second.front().data() + 16, 8);
  const std::int64_t start = monotonic_ns() + 20'000'000;
  int sent = 0;
  for (auto& [trigger, frame] : frames) {
    if (++sent > 80) break;
    std::int64_t exposure = 0;
    std::memcpy(&exposure, frame.front().data() + 16, 8);
    const std::int64_t moved = start + (exposure - first_exposure);
    // Sent 2 ms after the exposure, as a camera's FPGA would.
    while (monotonic_ns() < moved + 2'000'000) {
      gcs.ReceiveWaiting();
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
    for (auto& d : frame) {
      std::memcpy(d.data() + 16, &moved, 8);
      ASSERT_EQ(
          sendto(sender, d.data(), d.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof(to)),
          static_cast<ssize_t>(d.size()));
    }
  }
  close(sender);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  gcs.ReceiveWaiting();
  controller.Signal(SIGTERM);
  ASSERT_EQ(controller.Wait(60), 0) << controller.err();
  // 0.4 s of flight at 500 Hz: 200 commands per unit, less the track's start and any frames the
  // loaded machine delivered late (the sanitizer build's perception falls behind: 55 there).
  for (std::size_t k = 0; k < gcs.tracking.size(); ++k)
    EXPECT_GT(gcs.tracking[k], kRealTime ? 100u : 10u) << "unit " << k;
}

// Sim mode's court: the simulator's shots in real time, its cameras' datagrams over loopback UDP
// into the perception thread. Every datagram sent is received; the triangulated points are those
// the offline replay of `ace-tool sim run` of the same seed gives, trigger by trigger (the same
// shots and masks, stamped on the process clock; the frame deadline is long, so that a loaded
// machine's late datagram does not leave a camera out); the court's truth in the log scores the
// live perception; and the gcs thread follows the ball.
TEST(ControllerCli, SimModesCourtPlaysTheSimulatorsShotsThroughThePerception) {
  const DataOptions options = SourceTreeOptions();
  const std::string& data = options.text;
  const auto reference = TestDir() / "court_reference.mcap";
  const auto offline = TestDir() / "court_offline.mcap";
  ASSERT_EQ(
      RunTool(data + "sim run --shots 1 --robot hold --render cameras --out " + reference.string())
          .status,
      0);
  ASSERT_EQ(
      RunTool(data + "replay perception --log " + reference.string() + " --out " + offline.string())
          .status,
      0);
  const auto points_of = [](const std::filesystem::path& path) {
    std::map<std::uint64_t, std::array<double, 3>> points;
    io::McapReader(path).ReadMessages(
        [&](const io::McapMessage& m) {
          msgs::TriangulatedBall b;
          if (msgs::DecodeCdr(m.data, b)) points[b.trigger_index()] = b.p();
        },
        "/perception/ball_3d");
    return points;
  };
  const auto expected = points_of(offline);
  ASSERT_GT(expected.size(), 80u);  // (91: the ball flies past the holding robot)

  GcsUnits gcs;
  const std::string& ports = gcs.ports;
  gcs.StartDraining();
  const auto recorded = TestDir() / "court_recorded.mcap";
  const ToolResult r = RunBinary(
      "ace-controller", data + "--duration " + (kRealTime ? "2" : "8") +
                            " --set daemon.perception.ports=[0] --set "
                            "daemon.court.enabled=true --set daemon.telemetry.enabled=false "
                            "--set perception.pipeline.deadline=1.0 "
                            "--set daemon.gcs.ports=[" +
                            ports + "] --record " + recorded.string());
  gcs.StopDraining();
  ASSERT_EQ(r.status, 0) << r.err;
  unsigned long long datagrams = 0, shots = 0, sent = 0;
  const std::size_t at = r.out.find("; court: ");
  ASSERT_NE(at, std::string::npos) << r.out;
  ASSERT_EQ(std::sscanf(r.out.c_str() + at, "; court: %llu shots, %llu datagrams", &shots, &sent),
            2)
      << r.out;
  const std::size_t d = r.out.find(" datagrams, ");
  ASSERT_NE(d, std::string::npos);
  datagrams = std::stoull(r.out.substr(r.out.rfind(' ', d - 1) + 1));
  EXPECT_GT(sent, kRealTime ? 1000u : 100u) << r.out;
  EXPECT_EQ(datagrams, sent) << r.out;

  const auto got = points_of(recorded);
  // 2 s of the court, less its start: the first shot and the start of the second (the sanitizer
  // build renders some 30 times slower than real time: a part of the first shot in 8 s).
  ASSERT_GT(got.size(), kRealTime ? 80u : 10u);
  std::size_t compared = 0;
  for (const auto& [trigger, p] : got) {
    const auto e = expected.find(trigger);
    if (e == expected.end()) continue;  // (the second shot: not in the reference)
    ++compared;
    for (int i = 0; i < 3; ++i)
      ASSERT_NEAR(p[i], e->second[i], 1e-9) << "trigger " << trigger;
  }
  EXPECT_GT(compared, 10u);
  // The court's truth is in the log too: the live perception measured against it.
  const ToolResult eval = RunTool("eval perception " + recorded.string());
  ASSERT_EQ(eval.status, 0) << eval.err;
  const nlohmann::json e = nlohmann::json::parse(eval.out);
  EXPECT_LT(e["point_error_mm"]["rms"].get<double>(), 2.0) << eval.out;
  if (!kRealTime) return;
  EXPECT_GT(e["detection_rate"].get<double>(), 0.99) << eval.out;
  EXPECT_EQ(compared, expected.size());
  // The units follow the ball for most of its flight (the rest: home between shots).
  const std::uint64_t commands = gcs.total(gcs.received), tracking = gcs.total(gcs.tracking);
  EXPECT_GT(tracking, commands / 3) << tracking << " of " << commands;
  // And aim at it: the court's truth through each unit's commanded mirrors (96 to 98 % within
  // 20 px over 5 s here; the rest is the tracks' first frames).
  const ToolResult gaze = RunTool(data + "eval gaze " + recorded.string());
  ASSERT_EQ(gaze.status, 0) << gaze.err;
  for (const auto& u : nlohmann::json::parse(gaze.out)["units"]) {
    EXPECT_GT(u["aim_error_px"]["count"].get<int>(), 100) << gaze.out;
    EXPECT_LT(u["aim_error_px"]["median"].get<double>(), 5.0) << gaze.out;
    EXPECT_GT(u["within_20px"].get<double>(), 0.9) << gaze.out;
  }
}

TEST(ControllerCli, ConfigurationErrorsExitWithTwoAndNameTheKey) {
  const ToolResult bad = RunBinary("ace-controller", "--set daemon.can.cycle=0.0015");
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.err.find("daemon.can.cycle"), std::string::npos) << bad.err;
  const ToolResult replay = RunBinary("ace-controller", "--mode replay");
  EXPECT_EQ(replay.status, 2);
  EXPECT_NE(replay.err.find("replay mode needs --log"), std::string::npos) << replay.err;
  const ToolResult log = RunBinary("ace-controller", "--mode sim --log x.mcap");
  EXPECT_EQ(log.status, 2);
  EXPECT_NE(log.err.find("--log is for --mode replay"), std::string::npos) << log.err;
}

}  // namespace
}  // namespace ace::test
