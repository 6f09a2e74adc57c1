/// exo_experiment: runs a named learning scenario in-process (libraries + simulator, one step
/// after the other, deterministic per seed) for every algorithm x lambda x seed it names, and
/// writes the learning curves, convergence table and gain schedules as CSV / JSON lines for
/// scripts/plot_experiment.sh. The scenario files of the paper's experiments are in
/// deploy/experiments/; docs/results.md gives the command behind every figure.

#include <signal.h>
#include <sys/utsname.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "distributed.hpp"
#include "logging/logging.hpp"
#include "run.hpp"
#include "scenario.hpp"

namespace {

using namespace exo::experiment;
namespace fs = std::filesystem;

constexpr const char* kHelp = R"(usage: exo_experiment --config SCENARIO.yaml [options]

Runs the scenario's learning runs in-process: for every algorithm x lambda x seed, the
simulated exoskeleton and pilot walk (or swing) under exo_trajectory's generator and
exo_impedance's controller, and exo_learner's planner learns one rollout per gait cycle.
After every update the mean policy is evaluated on a copy of the simulation. Deterministic
for a given scenario and seed; faster than real time.

options:
  --config FILE     the scenario (YAML, section `experiment:`; keys in docs/results.md)
  --out DIR         output folder [results/<scenario name>]
  --quick           at most 2 seeds and 5 updates per run (a smoke run); with --distributed
                    5 updates and 10 s windows
  --distributed     run the scenario over the real processes instead (DDS, real time): the
                    services' files are written from deploy/config with the scenario's
                    settings into DIR/config, then deploy/demo.sh runs them for the
                    scenario's updates (one learner update per learned leg and loop), the
                    first algorithm, lambda and seed; summary and plots in DIR
  --window S        --distributed: seconds of the start policy before and of the learned
                    mean after learning [30]
  --bin DIR         --distributed: the service executables [this program's directory]
  --deploy-config DIR  --distributed: sim.yaml, can_io.yaml, frame_map.yaml from here
                    [the source tree's deploy/config]
  --seeds N         override experiment.seeds
  --updates N       override experiment.updates
  --jobs N          runs in parallel threads [1]
  --model-mass-error E  override experiment.model_mass_error (e.g. -0.2: the controller's
                    segment masses 20 % too light, for SAC and impedance alike)
  --log-level L     trace, debug, info, warn, error [info]
  --help            this text

output (in DIR): curves.csv (one row per run and update), curves_summary.csv (median and
quartiles over seeds per algorithm, lambda and update), convergence.csv (updates to
convergence per algorithm and lambda), runs.jsonl (one line per run), gains.csv (initial and
final K_P schedule of the first seed), run_info.txt (command, scenario, machine).
Plots: scripts/plot_experiment.sh DIR.
A bad scenario exits with code 2 and one line naming the key; Ctrl-C stops after the current
step and writes what is done (exit code 130).
)";

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

struct Args {
  std::string config, out, log_level = "info";
  bool quick = false;
  long seeds = -1, updates = -1, jobs = 1;
  std::optional<double> mass_error;
  bool distributed = false;
  long window = 30;
  std::string bin, deploy_config = EXO_SOURCE_DIR "/deploy/config";
};

long parse_count(const std::string& flag, const std::string& v, long lo, long hi) {
  char* end = nullptr;
  const long n = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || n < lo || n > hi) {
    throw std::invalid_argument(flag + ": '" + v + "' is not an integer in [" + std::to_string(lo) +
                                ", " + std::to_string(hi) + "]");
  }
  return n;
}

Args parse_args(int argc, char** argv, bool& help) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string f = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(f + " needs a value");
      return argv[++i];
    };
    if (f == "--help" || f == "-h") {
      help = true;
    } else if (f == "--config") {
      a.config = value();
    } else if (f == "--out") {
      a.out = value();
    } else if (f == "--quick") {
      a.quick = true;
    } else if (f == "--seeds") {
      a.seeds = parse_count(f, value(), 1, 1000);
    } else if (f == "--updates") {
      a.updates = parse_count(f, value(), 1, 10000);
    } else if (f == "--jobs") {
      a.jobs = parse_count(f, value(), 1, 64);
    } else if (f == "--model-mass-error") {
      const std::string v = value();
      char* end = nullptr;
      const double e = std::strtod(v.c_str(), &end);
      if (v.empty() || *end != '\0' || !(e >= -0.5 && e <= 0.5)) {
        throw std::invalid_argument(f + ": '" + v + "' is not a number in [-0.5, 0.5]");
      }
      a.mass_error = e;
    } else if (f == "--distributed") {
      a.distributed = true;
    } else if (f == "--window") {
      a.window = parse_count(f, value(), 1, 3600);
    } else if (f == "--bin") {
      a.bin = value();
    } else if (f == "--deploy-config") {
      a.deploy_config = value();
    } else if (f == "--log-level") {
      a.log_level = value();
      if (!exo::logging::parse_level(a.log_level)) {
        throw std::invalid_argument("--log-level: '" + a.log_level + "' is not a level");
      }
    } else {
      throw std::invalid_argument("unknown option " + f);
    }
  }
  if (!help && a.config.empty()) throw std::invalid_argument("--config SCENARIO.yaml is required");
  return a;
}

std::string num(double v) {
  if (!std::isfinite(v)) return "nan";
  char b[40];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}
std::string json_num(double v) { return std::isfinite(v) ? num(v) : "null"; }

std::string algorithm(const RunSpec& s) {
  return std::string(exo::learning::algorithm_name(s.algorithm));
}

double quantile(std::vector<double> v, double q) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

std::string duration(double s) {
  const auto t = static_cast<long>(s + 0.5);
  char b[32];
  if (t >= 3600) {
    std::snprintf(b, sizeof b, "%ldh%02ldm", t / 3600, (t / 60) % 60);
  } else {
    std::snprintf(b, sizeof b, "%ldm%02lds", t / 60, t % 60);
  }
  return b;
}

void write_metrics(std::ostream& f, const Evaluation& e) {
  for (double v : e.force_rms_n) f << ',' << num(v);
  for (double v : e.force_peak_n) f << ',' << num(v);
  for (double v : e.tracking_rms_rad) f << ',' << num(v);
  for (double v : e.hip_range_rad) f << ',' << num(v);
}

constexpr const char* kMetricColumns =
    "force_rms_right_n,force_rms_left_n,force_peak_right_n,force_peak_left_n,"
    "track_rms_right_hip_rad,track_rms_right_knee_rad,track_rms_left_hip_rad,"
    "track_rms_left_knee_rad,hip_range_right_rad,hip_range_left_rad";

// SAC against the impedance controller before and after learning (first algorithm and lambda):
// medians over the seeds of every metric, per leg (Section 5.2, Figs. 12-14).
void write_comparison(const Scenario& sc, const std::vector<RunResult>& results,
                      const std::vector<std::pair<std::uint64_t, Evaluation>>& sac,
                      const fs::path& out) {
  std::vector<Evaluation> start, learned, sacs;
  for (const RunResult& r : results) {
    if (r.spec.algorithm != sc.algorithms.front() || r.spec.lambda != sc.lambdas.front()) continue;
    start.push_back(r.curve.front().mean);
    learned.push_back(r.curve.back().mean);
  }
  for (const auto& [seed, e] : sac) sacs.push_back(e);
  std::ofstream f(out / "comparison.csv");
  f << "controller,runs," << kMetricColumns << '\n';
  auto median_row = [&](const char* name, const std::vector<Evaluation>& v) {
    if (v.empty()) return;
    Evaluation m;
    auto med = [&](auto get) {
      std::vector<double> x;
      for (const Evaluation& e : v) x.push_back(get(e));
      return quantile(x, 0.5);
    };
    for (std::size_t i = 0; i < exo::kLegs; ++i) {
      m.force_rms_n[i] = med([&](const Evaluation& e) { return e.force_rms_n[i]; });
      m.force_peak_n[i] = med([&](const Evaluation& e) { return e.force_peak_n[i]; });
      m.hip_range_rad[i] = med([&](const Evaluation& e) { return e.hip_range_rad[i]; });
    }
    for (std::size_t j = 0; j < exo::kJoints; ++j) {
      m.tracking_rms_rad[j] = med([&](const Evaluation& e) { return e.tracking_rms_rad[j]; });
    }
    f << name << ',' << v.size();
    write_metrics(f, m);
    f << '\n';
  };
  median_row("sac", sacs);
  median_row("impedance_start", start);
  median_row("impedance_learned", learned);
  std::ofstream b(out / "baselines.csv");
  b << "controller,seed," << kMetricColumns << '\n';
  for (const auto& [seed, e] : sac) {
    b << "sac," << seed;
    write_metrics(b, e);
    b << '\n';
  }
}

void write_outputs(const Scenario& sc, const std::vector<RunResult>& results, const fs::path& out) {
  {
    std::ofstream f(out / "curves.csv");
    f << "algorithm,lambda,seed,update,sim_time_s,cost,batch_cost,best_cost,sigma,exploration,"
         "force_rms_right_n,force_rms_left_n,force_peak_right_n,force_peak_left_n,"
         "track_rms_right_hip_rad,track_rms_right_knee_rad,track_rms_left_hip_rad,"
         "track_rms_left_knee_rad,hip_range_right_rad,hip_range_left_rad,kp_mean_right_hip,"
         "kp_mean_right_knee,kp_mean_left_hip,kp_mean_left_knee\n";
    for (const RunResult& r : results) {
      for (const CurveRow& c : r.curve) {
        f << algorithm(r.spec) << ',' << num(r.spec.lambda) << ',' << r.spec.seed << ',' << c.update
          << ',' << num(c.sim_time_s) << ',' << num(c.mean.cost) << ',' << num(c.batch_cost) << ','
          << num(c.best_cost) << ',' << num(c.sigma) << ',' << num(c.exploration);
        for (double v : c.mean.force_rms_n) f << ',' << num(v);
        for (double v : c.mean.force_peak_n) f << ',' << num(v);
        for (double v : c.mean.tracking_rms_rad) f << ',' << num(v);
        for (double v : c.mean.hip_range_rad) f << ',' << num(v);
        for (double v : c.mean.mean_kp_nm_per_rad) f << ',' << num(v);
        f << '\n';
      }
    }
  }
  {
    std::ofstream f(out / "curves_summary.csv");
    f << "algorithm,lambda,update,runs,cost_median,cost_q1,cost_q3,exploration_median,"
         "exploration_q1,exploration_q3\n";
    for (const auto a : sc.algorithms) {
      for (const double lambda : sc.lambdas) {
        for (std::size_t u = 0;; ++u) {
          std::vector<double> cost, expl;
          for (const RunResult& r : results) {
            if (r.spec.algorithm != a || r.spec.lambda != lambda || u >= r.curve.size()) continue;
            cost.push_back(r.curve[u].mean.cost);
            expl.push_back(r.curve[u].exploration);
          }
          if (cost.empty()) break;
          f << exo::learning::algorithm_name(a) << ',' << num(lambda) << ',' << u << ','
            << cost.size() << ',' << num(quantile(cost, 0.5)) << ',' << num(quantile(cost, 0.25))
            << ',' << num(quantile(cost, 0.75)) << ',' << num(quantile(expl, 0.5)) << ','
            << num(quantile(expl, 0.25)) << ',' << num(quantile(expl, 0.75)) << '\n';
        }
      }
    }
  }
  {
    std::ofstream f(out / "convergence.csv");
    f << "algorithm,lambda,runs,converged,updates_median,updates_q1,updates_q3,cost_initial_median,"
         "cost_final_median,force_rms_initial_median_n,force_rms_final_median_n\n";
    for (const auto a : sc.algorithms) {
      for (const double lambda : sc.lambdas) {
        std::vector<double> conv, c0, c1, f0, f1;
        std::size_t runs = 0;
        for (const RunResult& r : results) {
          if (r.spec.algorithm != a || r.spec.lambda != lambda || r.curve.empty()) continue;
          ++runs;
          if (r.converged) conv.push_back(static_cast<double>(r.converged_at));
          c0.push_back(r.curve.front().mean.cost);
          c1.push_back(r.curve.back().mean.cost);
          f0.push_back(r.curve.front().mean.force_rms_n[0] + r.curve.front().mean.force_rms_n[1]);
          f1.push_back(r.curve.back().mean.force_rms_n[0] + r.curve.back().mean.force_rms_n[1]);
        }
        if (runs == 0) continue;
        f << exo::learning::algorithm_name(a) << ',' << num(lambda) << ',' << runs << ','
          << conv.size() << ',' << num(quantile(conv, 0.5)) << ',' << num(quantile(conv, 0.25))
          << ',' << num(quantile(conv, 0.75)) << ',' << num(quantile(c0, 0.5)) << ','
          << num(quantile(c1, 0.5)) << ',' << num(quantile(f0, 0.5)) << ','
          << num(quantile(f1, 0.5)) << '\n';
      }
    }
  }
  {
    std::ofstream f(out / "gains.csv");
    f << "algorithm,lambda,seed,which,joint,phase_rad,kp_nm_per_rad\n";
    for (const RunResult& r : results) {
      if (r.spec.seed != sc.first_seed) continue;
      for (const auto* g : {&r.initial_gains, &r.final_gains}) {
        const char* which = g == &r.initial_gains ? "initial" : "final";
        for (std::size_t j = 0; j < exo::kJoints; ++j) {
          const auto& kp = g->kp_nm_per_rad[j];
          for (std::size_t i = 0; i < kp.size() && i < g->phase_rad[j].size(); ++i) {
            f << algorithm(r.spec) << ',' << num(r.spec.lambda) << ',' << r.spec.seed << ','
              << which << ',' << exo::kJointNames[j] << ',' << num(g->phase_rad[j][i]) << ','
              << num(kp[i]) << '\n';
          }
        }
      }
    }
  }
  {
    std::ofstream f(out / "runs.jsonl");
    for (const RunResult& r : results) {
      if (r.curve.empty()) continue;
      const Evaluation& a = r.curve.front().mean;
      const Evaluation& b = r.curve.back().mean;
      f << "{\"algorithm\":\"" << algorithm(r.spec) << "\",\"lambda\":" << num(r.spec.lambda)
        << ",\"seed\":" << r.spec.seed << ",\"updates\":" << r.curve.back().update
        << ",\"cost_initial\":" << json_num(a.cost) << ",\"cost_final\":" << json_num(b.cost)
        << ",\"converged_at\":" << (r.converged ? std::to_string(r.converged_at) : "null")
        << ",\"force_rms_initial_n\":[" << json_num(a.force_rms_n[0]) << ','
        << json_num(a.force_rms_n[1]) << "],\"force_rms_final_n\":[" << json_num(b.force_rms_n[0])
        << ',' << json_num(b.force_rms_n[1]) << "],\"records_discarded\":" << r.records_discarded
        << ",\"sim_s\":" << json_num(r.sim_s) << ",\"wall_s\":" << json_num(r.wall_s)
        << ",\"interrupted\":" << (r.interrupted ? "true" : "false") << "}\n";
    }
  }
}

// --distributed: the services' files from the scenario, then deploy/demo.sh on them.
int run_distributed(const Scenario& sc, const Args& args, const fs::path& out,
                    spdlog::logger& log) {
  const RunSpec spec{sc.algorithms.front(), sc.lambdas.front(), sc.first_seed};
  const std::size_t updates =
      args.quick ? std::min<std::size_t>(distributed_updates(sc), 5) : distributed_updates(sc);
  const long window = args.quick ? std::min(args.window, 10L) : args.window;
  std::string bin = args.bin;
  if (bin.empty()) bin = fs::read_symlink("/proc/self/exe").parent_path().string();
  try {
    write_service_configs(sc, spec, args.deploy_config, (out / "config").string(), out.string());
  } catch (const std::invalid_argument& e) {
    std::cerr << "config error: " << sc.file << ": " << e.what() << '\n';
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "exo_experiment: " << e.what() << '\n';
    return 1;
  }
  if (sc.world.intent_source == IntentSource::kTruth) {
    log.info(
        "event=note intent_source=truth has no distributed equivalent: exo_gait_phase's "
        "SPGP (trained by exo_learner) is the intent");
  }
  log.info(
      "event=distributed scenario={} algorithm={} lambda={} seed={} updates={} window_s={} "
      "config_dir={} bin={}",
      sc.name, algorithm(spec), num(spec.lambda), spec.seed, updates, window,
      (out / "config").string(), bin);
  std::vector<std::string> argv = {EXO_SOURCE_DIR "/deploy/demo.sh",
                                   "--bin",
                                   bin,
                                   "--config-dir",
                                   (out / "config").string(),
                                   "--updates",
                                   std::to_string(updates),
                                   "--window",
                                   std::to_string(window),
                                   "--out",
                                   out.string()};
  std::vector<char*> cargv;
  for (std::string& a : argv) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  const pid_t child = fork();
  if (child < 0) {
    std::cerr << "exo_experiment: fork failed\n";
    return 1;
  }
  if (child == 0) {
    execv(cargv[0], cargv.data());
    std::perror("exo_experiment: exec deploy/demo.sh");
    _exit(127);
  }
  // Ctrl-C reaches the script too (same process group); it stops the services and summarises.
  signal(SIGINT, SIG_IGN);
  int status = 0;
  while (waitpid(child, &status, 0) < 0 && errno == EINTR) {
  }
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  log.info("event=distributed_done exit_code={} out={}", code, out.string());
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  bool help = false;
  try {
    args = parse_args(argc, argv, help);
  } catch (const std::exception& e) {
    std::cerr << "exo_experiment: " << e.what() << " (see --help)\n";
    return 2;
  }
  if (help) {
    std::cout << kHelp;
    return 0;
  }
  exo::logging::LogConfig log_config;
  auto log = exo::logging::setup_logging("exo_experiment", log_config,
                                         exo::logging::parse_level(args.log_level));
  Scenario sc;
  try {
    sc = Scenario::load(args.config);
  } catch (const exo::config::ConfigError& e) {
    std::cerr << e.what() << '\n';
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "exo_experiment: " << args.config << ": " << e.what() << '\n';
    return 2;
  }
  if (args.mass_error) {
    // Relative to the deployed model, as the scenario key is.
    Scenario::apply_mass_error(sc.world.control.model,
                               (1.0 + *args.mass_error) / (1.0 + sc.model_mass_error) - 1.0);
    sc.model_mass_error = *args.mass_error;
  }
  if (args.seeds > 0) sc.seeds = static_cast<std::size_t>(args.seeds);
  if (args.updates > 0) sc.updates = static_cast<std::size_t>(args.updates);
  if (args.quick) {
    sc.seeds = std::min<std::size_t>(sc.seeds, 2);
    sc.updates = std::min<std::size_t>(sc.updates, 5);
  }
  const fs::path out = args.out.empty() ? fs::path("results") / sc.name : fs::path(args.out);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) {
    std::cerr << "exo_experiment: cannot create " << out << ": " << ec.message() << '\n';
    return 1;
  }
  if (args.distributed) return run_distributed(sc, args, out, *log);
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  std::vector<RunSpec> specs;
  for (const auto a : sc.algorithms) {
    for (const double lambda : sc.lambdas) {
      for (std::size_t s = 0; s < sc.seeds; ++s) specs.push_back({a, lambda, sc.first_seed + s});
    }
  }
  {
    std::ofstream info(out / "run_info.txt");
    info << "command:";
    for (int i = 0; i < argc; ++i) info << ' ' << argv[i];
    utsname u{};
    uname(&u);
    info << "\nscenario: " << fs::absolute(args.config).string()
         << "\nstart policy: " << sc.start_source << "\nruns: " << specs.size() << " (updates "
         << sc.updates << ", seeds " << sc.seeds << ")\nmachine: " << u.sysname << ' ' << u.release
         << ' ' << u.machine << ", " << std::thread::hardware_concurrency() << " cores\n";
  }
  log->info(
      "event=start scenario={} runs={} updates={} seeds={} jobs={} out={} start_policy=\"{}\"",
      sc.name, specs.size(), sc.updates, sc.seeds, args.jobs, out.string(), sc.start_source);

  std::vector<RunResult> results(specs.size());
  std::mutex mu;
  std::size_t next = 0, finished = 0;
  std::size_t updates_done = 0;
  const std::size_t updates_total = specs.size() * sc.updates;
  const auto t0 = std::chrono::steady_clock::now();
  auto last_print = t0 - std::chrono::seconds(10);
  std::string failure;
  const bool tty = isatty(STDERR_FILENO) != 0;
  const Progress progress = [&](const RunSpec& s, std::size_t u, std::size_t of) {
    std::lock_guard<std::mutex> l(mu);
    if (u > 0) ++updates_done;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_print < std::chrono::seconds(1) && u != of) return;
    last_print = now;
    const double elapsed = std::chrono::duration<double>(now - t0).count();
    const double remaining = updates_done == 0
                                 ? 0.0
                                 : elapsed * static_cast<double>(updates_total - updates_done) /
                                       static_cast<double>(updates_done);
    std::fprintf(stderr,
                 "%sprogress: runs %zu/%zu done, %s lambda=%s seed=%llu update %zu/%zu; updates "
                 "%zu/%zu, elapsed %s, remaining ~%s%s",
                 tty ? "\r" : "", finished, specs.size(), algorithm(s).c_str(),
                 num(s.lambda).c_str(), static_cast<unsigned long long>(s.seed), u, of,
                 updates_done, updates_total, duration(elapsed).c_str(),
                 duration(remaining).c_str(), tty ? "   " : "\n");
  };
  auto worker = [&] {
    for (;;) {
      std::size_t i;
      {
        std::lock_guard<std::mutex> l(mu);
        if (next >= specs.size() || g_stop.load() || !failure.empty()) return;
        i = next++;
      }
      try {
        RunResult r = run_learning(sc, specs[i], g_stop, progress);
        std::lock_guard<std::mutex> l(mu);
        log->info(
            "event=run_done algorithm={} lambda={} seed={} updates={} cost_initial={} "
            "cost_final={} converged_at={} force_rms_initial_n={} force_rms_final_n={} "
            "discarded={} sim_s={} wall_s={}",
            algorithm(r.spec), num(r.spec.lambda), r.spec.seed, r.curve.back().update,
            num(r.curve.front().mean.cost), num(r.curve.back().mean.cost),
            r.converged ? std::to_string(r.converged_at) : "none",
            num(r.curve.front().mean.force_rms_n[0] + r.curve.front().mean.force_rms_n[1]),
            num(r.curve.back().mean.force_rms_n[0] + r.curve.back().mean.force_rms_n[1]),
            r.records_discarded, num(r.sim_s), num(r.wall_s));
        results[i] = std::move(r);
        ++finished;
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> l(mu);
        failure = algorithm(specs[i]) + " lambda=" + num(specs[i].lambda) +
                  " seed=" + std::to_string(specs[i].seed) + ": " + e.what();
        return;
      }
    }
  };
  std::vector<std::thread> threads;
  for (long j = 0; j < args.jobs; ++j) threads.emplace_back(worker);
  for (auto& t : threads) t.join();
  if (tty) std::fprintf(stderr, "\n");

  std::vector<RunResult> done;
  for (RunResult& r : results) {
    if (!r.curve.empty()) done.push_back(std::move(r));
  }
  write_outputs(sc, done, out);
  if (sc.sac_baseline && failure.empty() && !g_stop.load()) {
    std::vector<std::pair<std::uint64_t, Evaluation>> sac;
    try {
      for (std::size_t k = 0; k < sc.seeds; ++k) {
        const std::uint64_t seed = sc.first_seed + k;
        sac.emplace_back(seed, evaluate_controller(sc, exo::control::ControlMode::kSac, seed));
        log->info("event=sac_baseline seed={} force_rms_right_n={} force_rms_left_n={}", seed,
                  num(sac.back().second.force_rms_n[0]), num(sac.back().second.force_rms_n[1]));
      }
    } catch (const std::exception& e) {
      failure = std::string("SAC baseline: ") + e.what();
    }
    write_comparison(sc, done, sac, out);
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!failure.empty()) {
    log->error("event=run_failed {}", failure);
    return 1;
  }
  if (g_stop.load()) {
    log->warn("event=interrupted runs_done={} of={} out={}", finished, specs.size(), out.string());
    return 130;
  }
  log->info("event=done runs={} wall_s={} out={}", finished, num(wall), out.string());
  std::printf("%s: %zu runs in %s; results in %s (plots: scripts/plot_experiment.sh %s)\n",
              sc.name.c_str(), finished, duration(wall).c_str(), out.string().c_str(),
              out.string().c_str());
  return 0;
}
