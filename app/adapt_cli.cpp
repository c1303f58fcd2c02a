// `kelvin adapt`: an adapted loop density from a pilot run (app/adapt_cli.hpp,
// docs/method.md section 5.2).
#include "app/adapt_cli.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "app/cli.hpp"
#include "io/atomic_file.hpp"
#include "io/snapshot_tracers.hpp"
#include "solver/loops/adapted.hpp"
#include "solver/loops/loops.hpp"

namespace kelvin::adapt {

namespace fs = std::filesystem;

namespace {

class AdaptError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string render(const AdaptCommand& cmd) {
  const fs::path dir(cmd.pilot);
  const fs::path summary = dir / "summary.json";
  if (!fs::is_regular_file(summary))
    throw AdaptError("missing pilot data: " + summary.string() + " not found (PILOT_DIR must be a `kelvin run --out` folder)");
  nlohmann::json sj;
  try {
    sj = nlohmann::json::parse(read_regular_file(summary, "the pilot's summary.json", 64u << 20));
  } catch (const std::exception& e) { throw AdaptError(summary.string() + ": " + e.what()); }
  if (!sj.contains("config") || !sj["config"].contains("rings") || !sj["config"]["rings"].is_array())
    throw AdaptError("missing pilot data: " + summary.string() + " has no config.rings");
  const auto& rings = sj["config"]["rings"];
  if (cmd.ring >= rings.size())
    throw AdaptError("--ring " + std::to_string(cmd.ring) + " does not exist: the pilot has " +
                     std::to_string(rings.size()) + " ring(s)" +
                     (rings.empty() ? "" : ", 0 to " + std::to_string(rings.size() - 1)));
  if (sj.contains("complete") && sj["complete"].is_boolean() && !sj["complete"].get<bool>())
    throw AdaptError("missing pilot data: the pilot run in " + dir.string() + " is incomplete (summary.json complete = false)");
  const auto& rj = rings[cmd.ring];
  LabelMap pilot_map;
  if (rj.value("parametrisation", std::string("uniform")) == "adapted") {
    try {
      pilot_map = LabelMap(rj.at("density").get<std::vector<double>>());
    } catch (const std::exception& e) {
      throw AdaptError(summary.string() + ": config.rings[" + std::to_string(cmd.ring) + "].density: " + e.what());
    }
  }
  // The pilot's output times and one snapshot at each.
  std::vector<double> times;
  try {
    times = sj.at("config").at("output").at("times").get<std::vector<double>>();
  } catch (const std::exception&) { throw AdaptError("missing pilot data: " + summary.string() + " has no config.output.times"); }
  const fs::path snapdir = dir / "snapshots";
  std::vector<SnapshotRing> snaps;
  if (fs::is_directory(snapdir))
    for (const auto& e : fs::directory_iterator(snapdir))
      if (e.path().extension() == ".nc") {
        try {
          snaps.push_back(read_snapshot_ring(e.path(), cmd.ring));
        } catch (const std::runtime_error& err) { throw AdaptError(std::string("missing pilot data: ") + err.what()); }
      }
  std::sort(snaps.begin(), snaps.end(), [](const SnapshotRing& a, const SnapshotRing& b) { return a.t < b.t; });
  for (double t : times) {
    const bool found = std::any_of(snaps.begin(), snaps.end(), [&](const SnapshotRing& s) {
      return std::abs(s.t - t) <= 1e-9 * std::max(1.0, std::abs(t));
    });
    if (!found)
      throw AdaptError("missing pilot data: output time t = " + num(t) + " has no snapshot in " + snapdir.string() +
                       " (run the pilot with output.snapshots = output.revolutions: the monitor is a maximum over "
                       "every output time)");
  }
  if (snaps.empty()) throw AdaptError("missing pilot data: no snapshots in " + snapdir.string());
  const double dx = sj.value("resolution_length", NAN);
  // Loops and the pilot's diagnostics (loops.hpp loop_geometry at the pilot's full M).
  std::vector<PilotLoop> loops;
  std::ostringstream head;
  head << "# kelvin adapt:";
  for (std::size_t i = 1; i < cmd.args.size(); ++i) head << ' ' << cmd.args[i];
  head << "\n# monitor (docs/method.md section 5.2): modes " << cmd.modes << ", floor " << num(cmd.floor)
       << ", curvature " << num(cmd.curvature) << "; pilot ring " << cmd.ring << " "
       << (pilot_map.uniform() ? "uniform" : "adapted (" + std::to_string(pilot_map.modes()) + " modes)") << "\n";
  for (const SnapshotRing& s : snaps) {
    Tracers tr;
    tr.p.resize(s.x.size(), false);
    tr.p.x = s.x;
    tr.p.y = s.y;
    Ring r;
    r.offset = 0;
    r.M = s.x.size();
    r.sample_M = {r.M};
    const LoopGeometry g = loop_geometry(tr, r, r.M);
    head << "# pilot t = " << num(s.t) << ": M " << r.M << ", length " << num(g.length) << ", max_segment_dx "
         << num(g.max_segment / dx) << ", max_turning_deg " << num(g.max_turning * 180 / std::numbers::pi) << "\n";
    loops.push_back(PilotLoop{s.x, s.y});
  }
  MonitorOptions opt;
  opt.modes = cmd.modes;
  opt.floor = cmd.floor;
  opt.curvature = cmd.curvature;
  std::vector<double> c;
  try {
    c = adapted_density(loops, pilot_map, opt);
  } catch (const std::invalid_argument& e) { throw AdaptError(e.what()); }
  const double lb = density_lower_bound(c);
  head << "# density: " << c.size() << " coefficients, proven min rho/a0 " << num(lb) << "\n";
  std::string out = head.str();
  const std::string key = "rings[" + std::to_string(cmd.ring) + "]";
  out += key + ".parametrisation=\"adapted\"\n" + key + ".density=[";
  for (std::size_t i = 0; i < c.size(); ++i) out += (i ? "," : "") + num(c[i]);
  out += "]\n";
  return out;
}

}  // namespace

CLI::App* add_adapt_subcommand(CLI::App& app, AdaptCommand& cmd) {
  CLI::App* sub = app.add_subcommand(
      "adapt", "An adapted loop density from a pilot run (docs/method.md section 5.2): prints --set overrides.");
  sub->add_option("pilot", cmd.pilot,
                  "The pilot's output folder (kelvin run --out), with summary.json and a snapshot at every output "
                  "time (required)")
      ->required();
  sub->add_option("--ring", cmd.ring, "The ring to adapt (default 0)");
  sub->add_option("--modes", cmd.modes, "Fourier modes K of the density (default 64; 1 <= K < M/2, K <= 1024)")
      ->check(CLI::Range(std::size_t{1}, kMaxDensityModes));
  sub->add_option("--floor", cmd.floor, "Lower bound of rho / a0, in (0, 1) (default 0.1)")
      ->check(CLI::Range(0.0, 1.0));
  sub->add_option("--curvature", cmd.curvature, "Weight c >= 0 of the turning term of the monitor (default 1)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("-o,--out", cmd.out, "Write the overrides to FILE, atomically (default: standard output)");
  return sub;
}

int run_adapt_command(const AdaptCommand& cmd) {
  if (!(cmd.floor > 0 && cmd.floor < 1)) {
    cli::error("--floor = " + num(cmd.floor) + " must lie in (0, 1) (rho >= floor * a0 > 0)", "adapt");
    return cli::exit_usage;
  }
  std::string text;
  try {
    text = render(cmd);
  } catch (const AdaptError& e) {
    cli::error(e.what(), "adapt");
    return cli::exit_usage;
  }
  if (cmd.out.empty()) {
    std::cout << text;
    return cli::exit_ok;
  }
  try {
    write_file_atomic(cmd.out, text);
  } catch (const std::exception& e) {
    cli::error(std::string("cannot write ") + cmd.out + ": " + e.what(), "adapt");
    return cli::exit_failure;
  }
  return cli::exit_ok;
}

}  // namespace kelvin::adapt
