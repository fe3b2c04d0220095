// ace-tool: the command-line entry to Ace's modules (physics, logs, benchmarks, the demo).
// Every subcommand takes --config FILE and repeated --set key.path=value; errors in the input
// exit with status 2 and one message on stderr.
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "ace/app/config.hpp"
#include "bench_command.hpp"
#include "calib_command.hpp"
#include "dds_command.hpp"
#include "demo_command.hpp"
#include "events_command.hpp"
#include "json_input.hpp"
#include "log_command.hpp"
#include "perception_command.hpp"
#include "physics_command.hpp"
#include "plan_command.hpp"
#include "qp_command.hpp"
#include "sim_command.hpp"
#include "spin_command.hpp"

namespace {

struct GlobalOptions {
  std::string config_file;
  std::vector<std::string> overrides;

  std::optional<std::filesystem::path> File() const {
    if (config_file.empty()) return std::nullopt;
    return std::filesystem::path(config_file);
  }
};

}  // namespace

int main(int argc, char** argv) {
  namespace app = ace::app;
  namespace core = ace::core;
  namespace tool = ace::tool;
  CLI::App cli{"Ace command-line tool: physics, logs, benchmarks and the demo"};
  cli.fallthrough();
  cli.require_subcommand(1);
  GlobalOptions global;
  cli.add_option("--config", global.config_file,
                 "YAML file layered on the built-in config/default.yaml");
  cli.add_option("--set", global.overrides, "override one value: key.path=value (repeatable)");

  CLI::App* physics =
      cli.add_subcommand("physics", "ball models as a JSON service (stdin -> stdout)");
  physics->require_subcommand(1);
  std::string mcap_out;
  CLI::App* predict = physics->add_subcommand("predict", "trajectory with contact events");
  predict->add_option("--mcap", mcap_out, "also write the trajectory to this MCAP log");
  physics->add_subcommand("table-contact", "state after a bounce on the table");
  physics->add_subcommand("racket-contact", "state after a racket contact");

  CLI::App* log = cli.add_subcommand("log", "inspect MCAP logs");
  log->require_subcommand(1);
  std::string log_file;
  std::string topic;
  CLI::App* info = log->add_subcommand("info", "topics, schemas, counts, time range");
  info->add_option("file", log_file, "MCAP file")->required();
  CLI::App* cat = log->add_subcommand("cat", "one JSON object per message");
  cat->add_option("file", log_file, "MCAP file")->required();
  cat->add_option("--topic", topic, "only this topic");

  CLI::App* dds = cli.add_subcommand("dds", "ace-controller's telemetry and commands (Fast DDS)");
  dds->require_subcommand(1);
  int dds_domain = -1;
  double dds_timeout = 5.0;
  int dds_count = 0;
  std::string dds_topic;
  std::string dds_kind;
  std::string dds_policy;
  CLI::App* dds_echo = dds->add_subcommand("echo", "print a topic's samples as JSON lines");
  dds_echo
      ->add_option("topic", dds_topic,
                   "/robot/state, /diagnostics/can, /perception/ball_state or /command/result")
      ->required();
  dds_echo->add_option("--count", dds_count, "stop after this many samples (0 = no limit)");
  CLI::App* dds_send = dds->add_subcommand("send-command", "send ace-controller a command");
  dds_send->add_option("kind", dds_kind, "arm, disarm, stop, select-policy or serve")->required();
  dds_send->add_option("--policy", dds_policy, "select-policy: the policy's name");
  for (CLI::App* sub : {dds_echo, dds_send}) {
    sub->add_option("--domain", dds_domain, "DDS domain id (default: daemon.telemetry.domain)");
    sub->add_option("--timeout", dds_timeout, "give up after this many seconds without a sample");
  }

  CLI::App* events = cli.add_subcommand("events", "event-camera recordings (EVT 3.0 .raw files)");
  events->require_subcommand(1);
  std::string events_file;
  CLI::App* events_info =
      events->add_subcommand("info", "header, event count, time range, rate, decoder counters");
  events_info->add_option("file", events_file, ".raw file (EVT 3.0)")->required();
  tool::EventsRenderRequest render_request;
  std::string render_out;
  CLI::App* events_render = events->add_subcommand(
      "render", "the simulated GCS event camera at a spinning ball, written as a .raw file");
  events_render->add_option("--spin-rps", render_request.spin_rps, "revolutions per second")
      ->capture_default_str();
  events_render->add_option("--axis", render_request.axis, "spin axis x,y,z (world)")
      ->delimiter(',')
      ->capture_default_str();
  events_render->add_option("--velocity", render_request.velocity, "ball velocity x,y,z [m/s]")
      ->delimiter(',')
      ->capture_default_str();
  events_render->add_option("--distance", render_request.distance, "camera to ball [m]")
      ->capture_default_str();
  events_render->add_option("--focal-px", render_request.focal_px, "focal length [px]")
      ->capture_default_str();
  events_render->add_option("--duration", render_request.duration, "seconds to render")
      ->capture_default_str();
  events_render->add_option("--seed", render_request.seed, "noise and threshold seed")
      ->capture_default_str();
  events_render->add_option("--out", render_out, ".raw file to write")->required();

  CLI::App* config = cli.add_subcommand("config", "the resolved configuration");
  config->require_subcommand(1);
  CLI::App* dump = config->add_subcommand("dump", "print the merged YAML");
  config->add_subcommand("check", "load and validate, print nothing on success");

  CLI::App* bench = cli.add_subcommand(
      "bench",
      "Google Benchmark suites: physics, mcap, robot, sim, control, perception, spin, policy, all");
  std::string suite;
  std::vector<std::string> bench_args;
  bench
      ->add_option("suite", suite,
                   "physics | mcap | robot | sim | control | perception | spin | policy | all")
      ->required()
      ->check(CLI::IsMember(
          {"physics", "mcap", "robot", "sim", "control", "perception", "spin", "policy", "all"}));
  bench->add_option("benchmark_args", bench_args, "passed to Google Benchmark (after --)");
  bench->allow_extras();

  CLI::App* sim = cli.add_subcommand("sim", "the simulator's tools");
  sim->require_subcommand(1);
  CLI::App* shots = sim->add_subcommand("shots", "sample initial states, print them as CSV");
  std::size_t shot_count = 10;
  std::uint64_t shot_seed = 0;
  shots->add_option("--n", shot_count, "number of initial states")->check(CLI::Range(1, 10000000));
  CLI::Option* seed_option = shots->add_option("--seed", shot_seed, "seed (default: sim.seed)");

  CLI::App* run = sim->add_subcommand("run", "play episodes, record truth and measurements");
  std::size_t run_shots = 10;
  std::uint64_t run_seed = 0;
  std::string run_out;
  std::string run_robot = "hold";
  run->add_option("--shots", run_shots, "number of episodes")->check(CLI::Range(1, 10000000));
  CLI::Option* run_seed_option = run->add_option("--seed", run_seed, "seed (default: sim.seed)");
  run->add_option("--out", run_out, "MCAP log to write")->required();
  run->add_option("--robot", run_robot,
                  "hold: stay in the ready pose; scripted: swing from the truth; striker: the "
                  "model-based striker through the sensors and the step planner")
      ->check(CLI::IsMember({"hold", "scripted", "striker"}));
  std::vector<std::string> run_render;
  run->add_option("--render", run_render,
                  "sensors to render and record: cameras (the mask datagrams, /camera/<id>/mask), "
                  "events (the GCS units' event cameras and commands, /gcs/<k>/events and "
                  "/gcs/<k>/state)")
      ->check(CLI::IsMember({"cameras", "events"}));
  CLI::App* stats = sim->add_subcommand("stats", "outcomes and sensor statistics of a sim log");
  std::string stats_file;
  stats->add_option("file", stats_file, "MCAP log written by sim run")->required();

  CLI::App* qp = cli.add_subcommand("qp", "the dual active-set QP solver on a JSON problem");
  qp->require_subcommand(1);
  std::string qp_file;
  int qp_repeat = 1000;
  CLI::App* qp_solve = qp->add_subcommand("solve", "solve once, print x, y, exit flag as JSON");
  qp_solve->add_option("file", qp_file, "QP file (docs/control.md)")->required();
  CLI::App* qp_bench = qp->add_subcommand("bench", "median and p99 microseconds, cold and warm");
  qp_bench->add_option("file", qp_file, "QP file (docs/control.md)")->required();
  qp_bench->add_option("--repeat", qp_repeat, "solves of each kind")
      ->check(CLI::Range(1, 10000000));

  CLI::App* plan = cli.add_subcommand(
      "plan", "one policy step: JSON joint states and action on stdin, 1 kHz setpoints out");
  double plan_margin = 0.005;
  plan->add_option("--margin", plan_margin, "clearance the plan and its reset must keep [m]")
      ->check(CLI::Range(0.0, 1.0));

  CLI::App* replay = cli.add_subcommand("replay", "run a pipeline on a recorded log");
  replay->require_subcommand(1);
  CLI::App* replay_perception = replay->add_subcommand(
      "perception", "camera masks -> /perception/ball_3d, /perception/ball_state");
  std::string replay_in, replay_out;
  replay_perception->add_option("--log", replay_in, "MCAP log with /camera/<id>/mask")->required();
  replay_perception->add_option("--out", replay_out, "MCAP log to write")->required();
  std::vector<int> replay_drop;
  replay_perception
      ->add_option("--drop-cameras", replay_drop,
                   "camera ids whose masks are left out (failed cameras)")
      ->delimiter(',');
  CLI::App* replay_spin = replay->add_subcommand(
      "spin", "GCS events -> CMax per view (/spin/view/<k>) and fused (/spin/fused)");
  replay_spin->add_option("--log", replay_in, "MCAP log with /gcs/<k>/events")->required();
  replay_spin->add_option("--out", replay_out, "MCAP log to write")->required();
  CLI::App* replay_diff = replay->add_subcommand(
      "diff", "the first difference between two MCAP logs (exit 1 when they differ)");
  std::string diff_a, diff_b;
  std::vector<std::string> diff_ignore;
  replay_diff->add_option("a", diff_a, "MCAP log")->required();
  replay_diff->add_option("b", diff_b, "MCAP log")->required();
  replay_diff->add_option("--ignore", diff_ignore, "leave this topic out (repeatable)");
  CLI::App* eval = cli.add_subcommand("eval", "measure a replay against the truth");
  eval->require_subcommand(1);
  CLI::App* eval_perception = eval->add_subcommand(
      "perception", "3D and velocity errors, detection rate, processing time per frame");
  std::string eval_file;
  double eval_plane_x = -1.5;
  double eval_band = 0.1;
  eval_perception->add_option("file", eval_file, "MCAP log written by replay perception")
      ->required();
  eval_perception->add_option("--plane-x", eval_plane_x, "the robot's hitting plane x [m]");
  eval_perception->add_option("--band", eval_band, "states within this of the plane [m]")
      ->check(CLI::PositiveNumber);
  std::uint32_t eval_converged = 10;
  eval_perception->add_option("--converged", eval_converged,
                              "tracked states count from this many points into a track");

  CLI::App* eval_spin =
      eval->add_subcommand("spin", "magnitude and axis errors, latency, GCS tracking error");
  eval_spin->add_option("file", eval_file, "MCAP log written by replay spin")->required();
  double eval_min_spin = 5.0;
  eval_spin
      ->add_option("--min-spin-rps", eval_min_spin,
                   "estimates of a slower true spin are left out of the errors [rps]")
      ->capture_default_str();

  CLI::App* eval_gaze = eval->add_subcommand(
      "gaze", "the gaze commands' aim at the true ball (ace-controller's or replay mode's log)");
  eval_gaze->add_option("file", eval_file, "MCAP log with /gcs/<k>/state (and /truth/ball)")
      ->required();
  std::string eval_truth;
  eval_gaze->add_option("--truth", eval_truth,
                        "the log with /truth/ball, if not the file (replay mode's input log)");

  CLI::App* calib = cli.add_subcommand("calib", "camera rig calibration");
  calib->require_subcommand(1);
  CLI::App* place = calib->add_subcommand(
      "place", "CMA-ES camera placement (perception.placement): calibration files, coverage");
  std::string place_out = "calibration";
  place->add_option("--out", place_out, "directory for the calibration files")
      ->capture_default_str();
  CLI::App* observe = calib->add_subcommand(
      "observe", "the ball's centres in recorded camera masks, as calib solve reads them");
  std::string observe_log, observe_out;
  observe->add_option("--log", observe_log, "MCAP log with /camera/<id>/mask")->required();
  observe->add_option("--out", observe_out, "CSV of frame,camera_id,u,v")->required();
  CLI::App* solve = calib->add_subcommand(
      "solve", "bundle adjustment of the rig (perception.calibration) from ball observations");
  std::string solve_observations, solve_out;
  std::vector<int> solve_fixed = {0, 1};
  bool solve_intrinsics = false;
  solve->add_option("--observations", solve_observations, "CSV of frame,camera_id,u,v")->required();
  solve->add_option("--out", solve_out, "directory for the solved calibration files")->required();
  solve->add_option("--fix", solve_fixed, "camera ids held at their pose (at least two)")
      ->delimiter(',')
      ->capture_default_str();
  solve->add_flag("--intrinsics", solve_intrinsics,
                  "also solve focal length, principal point, k1, k2");

  CLI::App* demo = cli.add_subcommand("demo", "predicted rally written to an MCAP log");
  std::string demo_output;
  demo->add_option("--output", demo_output, "log file (default: demo.output)")
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);

  CLI11_PARSE(cli, argc, argv);

  try {
    // Every subcommand validates --config and --set, whether or not it reads the values.
    // `sim run --seed` is a configuration override, so the log records the seed it used.
    if (*run && *run_seed_option)
      global.overrides.push_back("sim.seed=" + std::to_string(run_seed));
    const core::ConfigDocument document = app::LoadConfigDocument(global.File(), global.overrides);
    const app::AceConfig resolved = app::ParseAceConfig(document);
    if (*physics) {
      const std::string verb = physics->get_subcommands().front()->get_name();
      tool::RunPhysicsCommand(
          verb, document, std::cin, std::cout,
          mcap_out.empty() ? std::nullopt : std::optional<std::filesystem::path>(mcap_out));
      return 0;
    }
    if (*info) return tool::RunLogInfo(log_file, std::cout);
    if (*replay_perception)
      return tool::RunReplayPerception(resolved, replay_in, replay_out,
                                       {replay_drop.begin(), replay_drop.end()}, std::cout);
    if (*replay_spin) return tool::RunReplaySpin(resolved, replay_in, replay_out, std::cout);
    if (*eval_spin) return tool::RunEvalSpin(eval_file, eval_min_spin, std::cout);
    if (*eval_gaze)
      return tool::RunEvalGaze(resolved, eval_file, eval_truth.empty() ? eval_file : eval_truth,
                               std::cout);
    if (*replay_diff)
      return tool::RunReplayDiff(diff_a, diff_b, {diff_ignore.begin(), diff_ignore.end()},
                                 std::cout);
    if (*eval_perception)
      return tool::RunEvalPerception(eval_file, eval_plane_x, eval_band, eval_converged, std::cout);
    if (*cat) return tool::RunLogCat(log_file, topic, std::cout);
    if (*events_info) return tool::RunEventsInfo(events_file, std::cout);
    if (*events_render) {
      render_request.out = render_out;
      return tool::RunEventsRender(render_request, std::cout);
    }
    if (*dds) {
      const int domain = dds_domain >= 0 ? dds_domain : resolved.daemon.telemetry_domain;
      if (*dds_echo)
        return tool::RunDdsEcho(domain, dds_topic, dds_count, dds_timeout, std::cout, std::cerr);
      return tool::RunDdsSendCommand(domain, dds_kind, dds_policy, dds_timeout, std::cout);
    }
    if (*config) {
      if (*dump) std::cout << document.Dump() << '\n';
      return 0;
    }
    if (*bench) {
      for (const std::string& extra : bench->remaining())
        bench_args.push_back(extra);
      return tool::RunBenchmarks(suite, bench_args, resolved);
    }
    if (*shots) {
      return tool::RunSimShots(
          resolved, shot_count,
          *seed_option ? std::optional<std::uint64_t>(shot_seed) : std::nullopt, std::cout);
    }
    if (*qp_solve) return tool::RunQpSolve(qp_file, std::cout);
    if (*qp_bench) return tool::RunQpBench(qp_file, qp_repeat, std::cout);
    if (*plan) return tool::RunPlan(resolved, plan_margin, std::cin, std::cout);
    if (*place) return tool::RunCalibPlace(resolved.placement, place_out, std::cout);
    if (*observe) return tool::RunCalibObserve(resolved, observe_log, observe_out, std::cout);
    if (*solve) {
      return tool::RunCalibSolve(resolved, solve_observations, solve_out,
                                 {solve_fixed.begin(), solve_fixed.end()}, solve_intrinsics,
                                 std::cout);
    }
    if (*run)
      return tool::RunSimRun(resolved, run_shots, run_robot, run_out, run_render, std::cout);
    if (*stats) return tool::RunSimStats(stats_file, std::cout);
    if (*demo) {
      return tool::RunDemo(
          resolved,
          demo_output.empty() ? std::nullopt : std::optional<std::filesystem::path>(demo_output),
          std::cout, std::cerr);
    }
  } catch (const core::ConfigError& e) {
    std::cerr << "ace-tool: configuration error: " << e.what() << '\n';
    return 2;
  } catch (const tool::InputError& e) {
    std::cerr << "ace-tool: " << e.what() << '\n';
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "ace-tool: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
