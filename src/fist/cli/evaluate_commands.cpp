// `fist evaluate <task>`: the task's evaluation protocol for a trained FIST agent (or the task's
// reference policy, e.g. PointMaze's waypoint oracle), with any look-up, sampling and re-selection
// setting, in the variant's scene or one the task's scene options change.
#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <sstream>

#include "fist/agents/build_policy.h"
#include "fist/cli/args.h"
#include "fist/cli/dataset_flags.h"
#include "fist/cli/commands.h"
#include "fist/cli/policy_flags.h"
#include "fist/common/atomic_file.h"
#include "fist/common/error.h"
#include "fist/common/progress.h"
#include "fist/data/hdf5_io.h"
#include "fist/evaluation/policy_fit.h"
#include "fist/evaluation/rollout.h"
#include "fist/experiments/task.h"
#include "fist/tasks/registry.h"

namespace fist::cli {
namespace {

// The plan graph's nodes as CSV: where each lies, its cost to a demo's end and where it aims.
void write_graph_nodes(const ReplayGraph& graph, const std::string& path) {
  std::ostringstream csv;
  csv << "node,x,y,demo,cost,target_x,target_y\n";
  for (int64_t n = 0; n < graph.size(); ++n) {
    const float* s = graph.state(n);
    csv << n << ',' << s[0] << ',' << s[1] << ',' << (graph.is_demo_node(n) ? 1 : 0) << ',';
    if (graph.reaches_demos(n)) {
      const float* t = graph.target(n);
      csv << graph.cost_to_goal(n) << ',' << t[0] << ',' << t[1];
    } else {
      csv << ",,";
    }
    csv << '\n';
  }
  write_text_atomically(path, csv.str());
}

}  // namespace

std::optional<std::string> evaluate(const Task& task, const Argv& argv) {
  const std::string kind = task.variant_kind();
  const Budget paper = task.budget("paper");
  Args args("fist evaluate " + task.name() + " --demos FILE --out DIR (--skills MODEL | --oracle) [options]",
            "Evaluates a policy on " + task.title() + " as the paper does: start states of a protocol, each run "
            "several times, episodes capped; writes eval.json, eval.csv and rollouts.png to --out.");
  args.option("demos", "", "the demonstrations (HDF5) whose states the look-up pools (default: --policy's)", "FILE")
      .required("out", "output directory")
      .option("policy", "", "a policy spec (JSON: policy.json of fist reproduce's <method>/seed<k>/, or of an earlier "
              "fist evaluate); the policy flags given beside it override its settings", "FILE")
      .option(kind, task.variants().front(), "the " + kind + " whose scene the evaluation runs in");
  for (const auto& o : task.scene_options()) args.option(o.name, "", o.help);
  add_policy_options(args);
  add_plan_options(args);
  add_observation_keys_option(args);
  add_format_option(args, "trajectories", "trajectories-format");
  // A number of starts is drawn by the first protocol that draws them; the default is the task's
  // main protocol.
  const std::vector<EvaluationProtocol> all_protocols = task.protocols();
  const auto drawing = std::find_if(all_protocols.begin(), all_protocols.end(),
                                    [](const EvaluationProtocol& p) { return p.drawn; });
  const EvaluationProtocol& main_protocol = all_protocols.front();
  std::string protocols, protocol_runs_text;
  for (const auto& p : all_protocols) {
    protocols += (protocols.empty() ? "" : ", ") + p.name;
    protocol_runs_text += (protocol_runs_text.empty() ? "" : ", ") + p.name + " " + std::to_string(protocol_runs(p, paper));
  }
  args.option("starts", main_protocol.drawn ? std::to_string(paper.eval_starts) : main_protocol.name,
              (drawing == all_protocols.end() ? std::string()
                                              : "a number of start states drawn from --seed (protocol " + drawing->name +
                                                    "), or ") +
                  "a protocol: " + protocols + (drawing == all_protocols.end() ? std::string() : " (a drawn one draws " +
                  std::to_string(paper.eval_starts) + ")"))
      .option("runs", std::to_string(paper.eval_runs), "runs of every start (unless given, the protocol's: " + protocol_runs_text + ")")
      .option("max-steps", std::to_string(paper.max_steps), "episode cap")
      .option("env-threads", "", "threads that step the episodes' environments (default: the task's choice)")
      .option("seed", "0", "seed of the start states and of the policy's sampling")
      .option("trajectories", "", "also write the episodes (observations, actions, each episode's final observation) to this file (or Minari folder: --trajectories-format)")
      .option("plan-trace", "", "with --plan-data: write every step's choice (plan or demos, target, cost to the goal) to "
              "this CSV file")
      .option("plan-graph-csv", "", "with --plan-data: write the plan graph's nodes (first two coordinates, cost to the "
              "goal in skills, target's first two coordinates, demo or data) to this CSV file")
      .flag("oracle", "evaluate the task's reference policy instead of a FIST agent")
      .flag("quiet", "no progress line");
  if (!args.parse(argv)) return std::nullopt;
  std::map<std::string, std::string> scene_options;
  for (const auto& o : task.scene_options())
    if (!args.str(o.name).empty()) scene_options[o.name] = args.str(o.name);
  const std::string variant = task.variant_named(args.str(kind));
  const EvaluationScene scene = task.scene(variant, scene_options);
  // Where the results go, checked before any work.
  const std::string dir = args.str("out");
  check_writable_directory(dir, "--out");
  for (const char* file : {"trajectories", "plan-trace", "plan-graph-csv"})
    if (!args.str(file).empty()) {
      const std::filesystem::path parent = std::filesystem::path(args.str(file)).parent_path();
      check_writable_directory(parent.empty() ? "." : parent.string(), std::string("--") + file);
    }
  // The policy: a spec file with the flags given beside it as overrides, or the flags alone.
  const std::string spec_source = args.str("policy");
  PolicySpec spec;
  if (!args.is_set("oracle")) {
    if (spec_source.empty() && args.str("skills").empty())
      throw UsageError("give --skills MODEL or --policy SPEC.json (or --oracle)");
    spec = with_policy_flags(spec_source.empty() ? PolicySpec{} : read_policy_spec(spec_source), args, !spec_source.empty());
    check_policy_spec(spec, spec_source.empty() ? "the policy flags" : spec_source + " with the flags given");
    if (!spec.plan && (!args.str("plan-trace").empty() || !args.str("plan-graph-csv").empty()))
      throw UsageError("--plan-trace and --plan-graph-csv need --plan-data");
  }
  std::string demos_path = args.str("demos");
  if (demos_path.empty()) demos_path = spec.demos;
  if (demos_path.empty()) throw UsageError("give --demos FILE (or a --policy that names its demos)");
  spec.demos = demos_path;
  const Dataset demos = read_dataset(demos_path, read_options(args));
  // One environment of the scene, that every model and data file is checked against before the
  // first step (a model of another task would read and write past the arrays it is handed).
  const std::unique_ptr<Environment> probe = scene.environment();
  const std::string environment = task.title() + " " + variant;
  check_sizes_fit("--demos " + demos_path, demos.observation_dim(), demos.action_dim(), *probe, environment);
  std::string protocol = args.str("starts");
  int count = paper.eval_starts;
  if (!protocol.empty() && protocol.find_first_not_of("0123456789") == std::string::npos) {
    count = static_cast<int>(args.integer("starts"));
    if (count < 1) throw UsageError("--starts: at least 1 start state, got " + protocol);
    if (drawing == all_protocols.end())
      throw UsageError("--starts " + protocol + ": " + task.title() + " draws no starts; give a protocol: " + protocols);
    protocol = drawing->name;
  }
  const auto chosen = std::find_if(all_protocols.begin(), all_protocols.end(),
                                   [&](const EvaluationProtocol& p) { return p.name == protocol; });
  const auto starts = scene.starts(protocol, demos, count, args.seed("seed"));
  RolloutConfig rc;
  rc.runs = args.given("runs") || chosen == all_protocols.end() ? static_cast<int>(args.integer("runs"))
                                                                  : protocol_runs(*chosen, paper);
  rc.max_steps = static_cast<int>(args.integer("max-steps"));
  rc.seed = args.seed("seed");
  rc.env_threads = args.str("env-threads").empty() ? scene.env_threads : static_cast<int>(args.integer("env-threads"));
  if (rc.env_threads < 1) throw UsageError("--env-threads must be at least 1, got " + args.str("env-threads"));
  const int64_t batch = static_cast<int64_t>(starts.size()) * rc.runs;
  // Before the policy that writes to it, so it is closed after the policy is gone.
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> trace(nullptr, &std::fclose);
  std::unique_ptr<BatchPolicy> policy;
  std::string who = "FIST";
  if (args.is_set("oracle")) {
    if (!scene.reference) throw UsageError(task.title() + " has no reference policy for --oracle");
    policy = scene.reference(batch);
    who = scene.reference_name;
  } else {
    PolicyInputs in;
    in.demos = &demos;
    in.max_batch = batch;
    in.seed = args.seed("seed");
    in.check_sizes = [&](const std::string& what, int64_t observation_size, int64_t action_size) {
      check_sizes_fit(what, observation_size, action_size, *probe, environment);
    };
    in.name_of = [&](const std::string& key) { return spec_source.empty() ? flag_of(key) : spec_source + ": " + key; };
    BuiltPolicy built = build_policy(spec, in);
    if (built.anywhere) {
      const ReplayGraph& graph = built.anywhere->graph();
      std::fprintf(stderr, "plan graph: %lld nodes (%lld from the data), %lld links\n",
                   static_cast<long long>(graph.size()), static_cast<long long>(graph.offline_nodes()),
                   static_cast<long long>(graph.link_count()));
      if (!args.str("plan-graph-csv").empty()) write_graph_nodes(graph, args.str("plan-graph-csv"));
      if (!args.str("plan-trace").empty()) {
        trace.reset(std::fopen(args.str("plan-trace").c_str(), "w"));  // its folder was made above
        if (!trace) throw Error("--plan-trace " + args.str("plan-trace") + ": cannot write (" + std::strerror(errno) + ")");
        built.anywhere->trace_to(trace.get());
      }
      who = "FIST from anywhere";
    }
    // The policy as it ran, beside its results.
    write_text_atomically(dir + "/policy.json", to_json(built.spec));
    policy = std::move(built.policy);
  }
  const auto metrics = task.metrics();
  Progress progress("evaluate", batch, "episodes", !args.is_set("quiet"));
  const Rollouts ev = run_rollouts(scene.environment, scene.scorer, metrics, *policy, starts, rc, &progress);
  progress.finish();
  write_rollouts(ev, metrics, dir + "/eval.json", dir + "/eval.csv");
  if (!args.str("trajectories").empty()) {
    std::vector<double> low(static_cast<size_t>(probe->action_size())), high(low.size());
    probe->action_range(low.data(), high.data());
    write_dataset(args.str("trajectories"), rollouts_dataset(ev), write_options(args, low, high, "trajectories-format"));
  }
  // The picture names the scene: the variant, or the scene options that replace parts of it.
  std::string where = scene_options.empty() ? variant : std::string();
  for (const auto& [name, value] : scene_options)
    where += (where.empty() ? "" : " ") + name + "=" + std::filesystem::path(value).filename().string();
  scene.render(demos, ev, who + " on " + task.title() + " " + where, dir + "/rollouts.png");
  std::string line;
  char part[128];
  for (size_t m = 0; m < metrics.size(); ++m) {
    std::snprintf(part, sizeof part, "%s%s %.2f +- %.2f", m ? ", " : "", metrics[m].label.c_str(),
                  ev.summary.metrics[m].mean, ev.summary.metrics[m].spread);
    line += part;
  }
  std::printf("%s over %d episodes (%.0f env steps/s); written to %s\n", line.c_str(), ev.summary.episodes,
              ev.wall_seconds > 0 ? ev.env_steps / ev.wall_seconds : 0.0, dir.c_str());
  return dir + "/eval.json";
}

namespace {

int evaluate_task(const Task& task, const Argv& argv) {
  evaluate(task, argv);
  return 0;
}

}  // namespace

int evaluate_command(const Argv& argv) {
  std::vector<Subcommand> commands;
  for (const Task* t : tasks())
    commands.push_back({t->name(), "evaluate a FIST agent or the reference policy on " + t->title(),
                        [t](const Argv& a) { return evaluate_task(*t, a); }});
  return dispatch("fist evaluate", commands, argv);
}

}  // namespace fist::cli
