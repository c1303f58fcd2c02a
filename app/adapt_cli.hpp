#pragma once
// `kelvin adapt PILOT_DIR [--ring R] [--modes K] [--floor F] [--curvature C] [--out FILE]`:
// an adapted loop density (docs/method.md section 5.2) for ring R from a pilot run's tracer
// positions at every output time (PILOT_DIR/snapshots/snapshot_<tag>.nc: the pilot must be run
// with output.snapshots = output.revolutions) and its resolved configuration
// (PILOT_DIR/summary.json, which says where the pilot's own tracers sat: uniform or adapted).
// Output (FILE, written atomically, or standard output): comment lines '#' (the command, the
// pilot's loop diagnostics max_segment_dx and max_turning_deg at each output time), then two
// overrides in `kelvin run --set` syntax, one per line:
//     rings[R].parametrisation="adapted"
//     rings[R].density=[a0,a1,b1,...]
// so the adapted run carries its map in its own case (and its summary.json), not a reference
// to the pilot.
// Exit codes (app/cli.hpp): 0 written; 1 writing failed; 2 bad command line, missing or
// unusable pilot data (naming the file or option).
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace kelvin::adapt {

struct AdaptCommand {
  std::string pilot;
  std::size_t ring = 0;
  std::size_t modes = 64;
  double floor = 0.1;
  double curvature = 1.0;
  std::string out;                 // empty: standard output
  std::vector<std::string> args;  // argv, for the comment line
};

CLI::App* add_adapt_subcommand(CLI::App& app, AdaptCommand& cmd);
int run_adapt_command(const AdaptCommand& cmd);

}  // namespace kelvin::adapt
