// The `kelvin` command (the only main()).
//
//   kelvin run CONFIG --out DIR [--set key=value ...] [--quiet] [--restart | --overwrite-checkpoint]
//       Read and validate the case file (overrides applied first), run it, then create DIR if
//       needed and write diagnostics.csv, circulation.csv, loops.csv and summary.json there
//       atomically, and print a summary table. A bad configuration writes nothing.
//       DIR/checkpoint.bin is written every output.checkpoint_every steps and on SIGINT/SIGTERM,
//       and removed when the run completes; --restart continues from it (io/checkpoint.hpp).
//       A run without --restart refuses a DIR that already holds a checkpoint (an interrupted
//       run's only way to continue) unless --overwrite-checkpoint says it may replace it.
//   kelvin --version
//       The version and the build (compiler, flags, build type).
//   kelvin keys
//       Print the documentation of every case-file key (Markdown).
//   kelvin reference --out DIR [--n 256] [--alpha-dx A] [--revolutions 3,6] [--m 64]
//       The Eulerian pseudo-spectral reference solution of the two-vortex case (reference/).
//   kelvin adapt PILOT_DIR [--ring R] [--modes K] [--floor F] [--curvature C] [--out FILE]
//       An adapted loop density from a pilot run (app/adapt_cli.hpp, docs/method.md section 5.2).
//   kelvin study SPEC --out DIR [--size smoke] [--list | --count | --case I | --merge] [--gate]
//       Run a study (app/study_cli.hpp): cases, resumable records, tables, the gate.
//
// Exit codes: 0 success; 1 the run or the writing failed (a run that stopped early on a numerical
// fault still writes what it has, marked incomplete); 2 bad command line or configuration;
// 128 + N when signal N (SIGINT, SIGTERM) stopped it.
// Example: kelvin run studies/two_vortex.toml --out out/two_vortex --set output.revolutions=[3]

#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#include <CLI/CLI.hpp>

#include "solver/run/threads.hpp"
#include "io/atomic_file.hpp"
#include "io/checkpoint.hpp"

#include "io/config_io.hpp"
#include "app/cli.hpp"
#include "app/progress.hpp"
#include "app/interrupt.hpp"
#include "io/provenance.hpp"
#include "solver/simd/dispatch.hpp"
#include "solver/diagnostics/stability.hpp"
#include "app/reference_cli.hpp"
#include "app/report_cli.hpp"
#include "app/adapt_cli.hpp"
#include "app/study_cli.hpp"
#include "solver/run/run.hpp"
#include "solver/initial/initial.hpp"
#include "io/run_output.hpp"

namespace {

using kelvin::cli::error;
using kelvin::cli::exit_failure;
using kelvin::cli::exit_ok;
using kelvin::cli::exit_usage;

int cmd_run(const std::vector<std::string>& args, const std::string& config_path, const std::string& out_dir,
            const std::vector<std::string>& sets, bool quiet, bool restart, bool overwrite_checkpoint) {
  namespace fs = std::filesystem;
  // 1. Configuration: every problem is reported before anything runs or is written.
  kelvin::RunConfig cfg;
  try {
    cfg = kelvin::load_config(config_path, sets);
  } catch (const kelvin::ConfigError& e) {
    error(e.what());
    return exit_usage;
  }
  if (const std::string problem = kelvin::output_dir_problem(out_dir); !problem.empty()) {
    error(problem);
    return exit_usage;
  }
  {
    // The names the run replaces (io/run_output.hpp; atomically, by rename): one that is not a
    // regular file (a folder, a FIFO) would fail only after the whole run was computed.
    std::error_code ec;
    // (With --restart a checkpoint.bin that is not a file is the restart's own error, below.)
    std::vector<std::string> names(std::begin(kelvin::kRunOutputFiles), std::end(kelvin::kRunOutputFiles));
    if (!restart) names.emplace_back(kelvin::checkpoint_file_name);
    for (const std::string& name : names) {
      const auto st = fs::symlink_status(fs::path(out_dir) / name, ec);
      if (fs::exists(st) && !fs::is_regular_file(st)) {
        error("--out " + out_dir + ": " + name + " exists and is not a regular file, so the run's " + name +
              " could not replace it; remove it or choose another --out");
        return exit_usage;
      }
    }
    const auto st = fs::status(fs::path(out_dir) / "snapshots", ec);
    if (fs::exists(st) && !fs::is_directory(st)) {
      error("--out " + out_dir + ": snapshots exists and is not a folder; remove it or choose another --out");
      return exit_usage;
    }
  }
  const fs::path checkpoint_path = fs::path(out_dir) / kelvin::checkpoint_file_name;
  // --restart: the checkpoint must be whole and belong to this configuration and binary.
  std::optional<kelvin::Checkpoint> resume;
  if (!restart && !overwrite_checkpoint) {
    // A checkpoint this run did not load would be replaced by its own checkpoints and deleted
    // when it completes: it may be the only way to continue another, interrupted run.
    std::error_code ec;
    if (fs::exists(fs::symlink_status(checkpoint_path, ec))) {
      error(checkpoint_path.string() +
            " exists: it is an interrupted run's checkpoint, which this run would replace and then delete. "
            "Continue that run with --restart (same case file and --set options), or pass "
            "--overwrite-checkpoint to discard it, or choose another --out");
      return exit_usage;
    }
  }
  if (restart) {
    try {
      std::error_code ec;
      if (!fs::exists(fs::symlink_status(checkpoint_path, ec)))
        throw kelvin::CheckpointError("--restart: " + checkpoint_path.string() +
                                      ": no checkpoint to restart from (a run writes one every "
                                      "output.checkpoint_every steps and when SIGINT or SIGTERM stops it)");
      resume = kelvin::read_checkpoint(checkpoint_path);
      kelvin::check_checkpoint_identity(resume->identity, kelvin::checkpoint_identity(cfg), checkpoint_path.string());
    } catch (const kelvin::CheckpointError& e) {
      error(e.what());
      return exit_usage;
    }
  }
  const kelvin::Provenance prov = kelvin::collect_provenance(args);
  if (const std::string w = kelvin::check_time_step(cfg); !w.empty() && !quiet) std::cerr << "kelvin: " << w << "\n";

  // 2. The run. Checkpoints go into DIR (created for the first one) atomically.
  kelvin::RunRecord rec;
  std::optional<kelvin::CheckpointIdentity> identity;
  try {
    kelvin::ProgressLine progress(!quiet);
    progress.set_prefix("kelvin: " + cfg.name);
    const double t_end = cfg.output_times.empty() ? 0.0 : cfg.output_times.back();
    kelvin::RunOptions opts;
    opts.progress = [&](long done, long total, double t) { progress.update(done, total, t, t_end); };
    opts.checkpoint_every = cfg.checkpoint_every;
    opts.stop = kelvin::interrupt_signal;
    opts.on_checkpoint = [&](const kelvin::RunState& st) {
      if (!identity) identity = kelvin::checkpoint_identity(cfg);
      kelvin::ensure_directory(out_dir);
      kelvin::write_file_atomic(checkpoint_path, kelvin::encode_checkpoint(st, *identity));
    };
    if (resume) {
      opts.resume = &resume->state;
      if (!quiet)
        std::cerr << "kelvin: restarting from " << checkpoint_path.string() << " at step " << resume->state.step
                  << " (t = " << resume->state.step * cfg.dt << ")\n";
    }
    rec = kelvin::run_case(cfg, opts);
    progress.finish();
  } catch (const kelvin::RestartMismatch& e) {
    error(checkpoint_path.string() + ": " + e.what());
    return exit_usage;
  } catch (const kelvin::InitialStateError& e) {
    // Found while building the lattice, before any step and any file.
    error(std::string("the initial state is not physical: ") + e.what());
    return exit_usage;
  } catch (const std::exception& e) {
    error(std::string("run failed: ") + kelvin::cli::what(e));
    return exit_failure;
  }

  // 3. Outputs, rendered in memory and written atomically into DIR (created only now).
  try {
    kelvin::write_run_outputs(out_dir, rec, prov);
  } catch (const std::exception& e) {
    error(std::string("writing outputs failed: ") + kelvin::cli::what(e));
    return exit_failure;
  }
  if (!rec.complete) {
    std::string where = "the diagnostics up to then are in " + out_dir + " (summary.json says complete: false)";
    std::error_code ec;
    if (rec.signal != 0 && fs::exists(checkpoint_path, ec))
      where += "; continue with: kelvin run " + config_path + " --out " + out_dir + " --restart (same --set options)";
    error("the run stopped early: " + rec.failure + "; " + where);
    return rec.signal != 0 ? kelvin::cli::exit_for_signal(rec.signal) : exit_failure;
  }
  if (!quiet) {
    // Loops whose C_M(0) is cancellation (pv.hpp circulation_defined): their e_M are NaN.
    for (const auto& c : rec.circulation)
      if (c.t == 0 && std::isnan(c.rel_error))
        std::cerr << "kelvin: warning: ring " << c.ring << " at M = " << c.M
                  << ": |C_M(0)| = " << std::abs(c.circulation) << " is below " << kelvin::kMinCirculationFraction
                  << " of the sum of its terms (or not finite); its relative circulation errors are undefined "
                     "(nan in circulation.csv and pv_loops.csv)\n";
  }
  {  // A complete run needs no checkpoint any more.
    std::error_code ec;
    fs::remove(checkpoint_path, ec);
  }
  if (!quiet) {
    std::cout << kelvin::format_summary_table(rec) << "\nwrote " << (fs::path(out_dir) / "").string()
              << "{diagnostics.csv, circulation.csv, loops.csv, summary.json"
              << (rec.pv.empty() ? "" : ", pv.csv, pv_loops.csv") << "}\n";
  }
  return exit_ok;
}

// The index of the `reference` subcommand in argv when it is the subcommand (only --threads N or
// --threads=N may stand before it), else 0.
int reference_position(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "reference") return i;
    if (a == "--threads")
      ++i;
    else if (a.rfind("--threads=", 0) != 0)
      return 0;
  }
  return 0;
}

int real_main(int argc, char** argv) {
  std::vector<std::string> args(argv, argv + argc);
  // `kelvin reference ...` has its own option parser (app/reference_cli.hpp); --threads N
  // may stand before or after the subcommand there too, and is taken out before that parser.
  if (int r = reference_position(argc, argv); r > 0) {
    std::vector<char*> rest{argv[r]};
    std::string threads_value;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (i == r) continue;
      if (a == "--threads" && i + 1 < argc)
        threads_value = argv[++i];
      else if (a.rfind("--threads=", 0) == 0)
        threads_value = a.substr(10);
      else
        rest.push_back(argv[i]);
    }
    if (!threads_value.empty()) {
      try {
        std::size_t used = 0;
        const int n = std::stoi(threads_value, &used);
        if (used != threads_value.size()) throw std::invalid_argument("");
        kelvin::set_solver_threads(n, kelvin::ThreadMode::adaptive);
      } catch (const std::exception&) {
        error("--threads " + threads_value + ": expected a whole number in [1, " + std::to_string(kelvin::kMaxThreads) +
              "] (see kelvin --help)");
        return exit_usage;
      }
    }
    return kelvin::reference::reference_main(static_cast<int>(rest.size()), rest.data());
  }

  CLI::App app{
      "kelvin: particle methods (SPH, HPM) on the rotating shallow-water equations, checked against "
      "Kelvin's circulation theorem.",
      "kelvin"};
  app.require_subcommand(0, 1);
  bool version = false;
  app.add_flag("--version", version, "Print the version and the build (compiler, flags, build type) and exit");
  int threads = 0;
  app.add_option("--threads", threads,
                 "OpenMP threads of the solver loops, 1 to 256, before or after the subcommand (default: "
                 "OMP_NUM_THREADS if set, else 1). More than one is used only when a calibration at start finds "
                 "them faster than one, e.g. not when another process holds a core (KELVIN_ADAPTIVE_THREADS=0 "
                 "keeps the count; the count used is in every output's provenance). Results are bitwise "
                 "reproducible for a given count and agree across counts to round-off (docs/determinism.md)")
      ->check(CLI::Range(1, kelvin::kMaxThreads));
  app.fallthrough();  // subcommands pass --threads up to here, so `kelvin run CASE --threads 2` works
  app.footer(
      "Exit codes: 0 success, 1 run or write failure, 2 bad command line or configuration.\n"
      "See `kelvin keys` for every case-file key; `kelvin reference --help` for the Eulerian reference.");

  std::string config_path, out_dir;
  std::vector<std::string> sets;
  bool quiet = false;
  CLI::App* run = app.add_subcommand("run", "Run a case file and write its diagnostics into --out DIR.");
  run->add_option("config", config_path, "Case file (TOML), e.g. studies/two_vortex.toml (required, no default)")
      ->required();
  run->add_option("-o,--out", out_dir,
                  "Output directory (required, no default; created if absent, files replaced atomically): "
                  "diagnostics.csv, circulation.csv, loops.csv, summary.json, pv.csv, pv_loops.csv, and "
                  "snapshots/snapshot_<revolutions>.nc plus gnuplot text files when output.snapshots is set, and "
                  "checkpoint.bin while a run is unfinished (output.checkpoint_every, SIGINT, SIGTERM); other files "
                  "in DIR are left alone")
      ->required();
  run->add_option("--set", sets,
                  "Override a case-file key before validation, as key=value with a TOML value in the key's unit "
                  "(`kelvin keys` lists every key, its default and unit), e.g. --set time.dt=0.005 "
                  "--set output.revolutions=[3] --set output.snapshots=[3] --set method.name=sph; repeatable "
                  "(default: none)")
      ->allow_extra_args(false)
      ->type_name("KEY=VALUE");
  run->add_flag("-q,--quiet", quiet, "No progress line and no summary table (default: off)");
  bool restart = false;
  bool overwrite_checkpoint = false;
  auto* restart_flag =
      run->add_flag("--restart", restart,
                    "Continue from DIR/checkpoint.bin (written every output.checkpoint_every steps and when SIGINT or "
                    "SIGTERM stops a run) to outputs bitwise identical to an uninterrupted run; the case file, --set "
                    "options and binary must be those of the interrupted run (default: off)");
  run->add_flag("--overwrite-checkpoint", overwrite_checkpoint,
                "Start from t = 0 even though DIR/checkpoint.bin exists, replacing it (without this a run refuses "
                "such a DIR, exit 2; default: off)")
      ->excludes(restart_flag);

  app.add_subcommand("keys", "Print every case-file key with its type, default, unit and allowed range (Markdown).");
  // Listed for --help only: `kelvin reference` is dispatched above, before this parser runs.
  app.add_subcommand("reference",
                     "Compute the Eulerian pseudo-spectral reference solution (see kelvin reference --help).")
      ->allow_extras();
  kelvin::study::StudyCommand study_cmd;
  kelvin::study::add_study_subcommand(app, study_cmd);
  kelvin::study::ReportCommand report_cmd;
  kelvin::study::add_report_subcommand(app, report_cmd);
  kelvin::adapt::AdaptCommand adapt_cmd;
  kelvin::adapt::add_adapt_subcommand(app, adapt_cmd);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) { return app.exit(e); } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    error(std::string(e.what()) + " (see kelvin --help)");
    return exit_usage;
  }

  try {
    kelvin::set_solver_threads(threads, kelvin::ThreadMode::adaptive);  // solver/run/threads.hpp: choose_thread_count
  } catch (const std::invalid_argument& e) {
    error(std::string(e.what()) + " (see kelvin --help)");
    return exit_usage;
  }
  try {
    kelvin::simd::kernels();  // a bad KELVIN_SIMD is refused before anything is written
  } catch (const kelvin::simd::TargetError& e) {
    error(e.what());
    return exit_usage;
  }

  if (version) {
    std::cout << kelvin::version_text();
    return exit_ok;
  }
  if (app.get_subcommands().empty()) {
    error("a subcommand is required: run, keys, reference, study, report or adapt (see kelvin --help)");
    return exit_usage;
  }
  if (app.got_subcommand("keys")) {
    std::cout << kelvin::config_keys_markdown();
    return exit_ok;
  }
  if (app.got_subcommand("report")) {
    report_cmd.args = args;
    return kelvin::study::run_report_command(report_cmd);
  }
  if (app.got_subcommand("adapt")) {
    adapt_cmd.args = args;
    return kelvin::adapt::run_adapt_command(adapt_cmd);
  }
  if (app.got_subcommand("study")) {
    study_cmd.args = args;
    return kelvin::study::run_study_command(study_cmd);
  }
  return cmd_run(args, config_path, out_dir, sets, quiet, restart, overwrite_checkpoint);
}

}  // namespace

int main(int argc, char** argv) {
  kelvin::apply_wait_policy(argv);  // first: may re-execute the process (solver/run/threads.hpp)
  kelvin::install_interrupt_handlers();
  try {
    const int code = real_main(argc, argv);
    // A failed write of what went to standard output (keys, the summary table, --version).
    if (!kelvin::cli::stdout_written() && code == exit_ok) return exit_failure;
    return code;
  } catch (const std::exception& e) { error(std::string("unexpected failure: ") + kelvin::cli::what(e)); } catch (...) {
    error("unexpected failure (unknown exception)");
  }
  return exit_failure;
}
