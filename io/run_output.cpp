// Run outputs: CSV time series, circulation and loop tables, summary.json, and the summary table.
#include "io/run_output.hpp"
#include "io/pv_csv.hpp"
#include "io/text.hpp"
#include "solver/diagnostics/stability.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <tuple>
#include <set>
#include <sstream>
#include <system_error>
#include <utility>

#include "io/atomic_file.hpp"
#include "io/config_io.hpp"
#include "io/snapshot_io.hpp"

namespace kelvin {
namespace {

constexpr double rad_to_deg = 180.0 / 3.14159265358979323846;

double revolutions_of(const Physics& ph, double t) { return ph.f0 != 0 ? t / ph.revolution_period() : std::nan(""); }

std::string csv_preamble(const RunRecord& rec, const Provenance& prov, const char* what) {
  std::string s = "# kelvin " + std::string(what) + "\n";
  s += "# case: " + rec.config.name + "\n";
  s += "# config_hash: " + config_hash(rec.config) + "\n";
  s += provenance_comment_lines(prov, "# ");
  if (rec.config.controls.any()) s += "# WARNING: negative controls are on (deliberately wrong scheme)\n";
  return s;
}

std::string render_diagnostics(const RunRecord& rec, const Provenance& prov) {
  std::string s = csv_preamble(rec, prov, "diagnostics: energy relative error is (H(t) - H(0)) / available energy");
  s += diagnostics_header;
  s += '\n';
  const Physics& ph = rec.config.physics;
  for (const auto& d : rec.diagnostics) {
    text::CsvLine line(s);
    for (double x : {d.t, revolutions_of(ph, d.t), d.mass, d.kinetic, d.potential, d.energy, d.energy_rel_error, d.px,
                     d.py, d.angular, d.energy_abs_max})
      line << x;
    line.end();
  }
  return s;
}

std::string render_circulation(const RunRecord& rec, const Provenance& prov) {
  std::string s = csv_preamble(rec, prov,
                               "circulation: C_M = sum_m (u_m + (f0/2) J X_m) . (X_m+1 - X_m-1)/2, "
                               "rel_error = (C_M(t) - C_M(0)) / C_M(0), abs_sum = the sum of the "
                               "quadrature's |terms| (round-off bound); the same three for the "
                               "quadratures forward (paper eq. 4.5), fourth and spectral "
                               "(docs/method.md section 5.1)");
  s += circulation_header;
  s += '\n';
  const Physics& ph = rec.config.physics;
  for (const auto& c : rec.circulation) {
    text::CsvLine line(s);
    line << c.t << revolutions_of(ph, c.t) << c.ring << c.M << c.circulation << c.rel_error << c.abs_sum;
    for (const auto& v : c.other) line << v.circulation << v.rel_error << v.abs_sum;
    line.end();
  }
  return s;
}

std::string render_loops(const RunRecord& rec, const Provenance& prov) {
  std::string s = csv_preamble(rec, prov,
                               "loops: length, signed area, largest turning angle [deg], "
                               "longest segment / resolution length");
  s += "# resolution_length: " + text::exact(rec.resolution_length) + "\n";
  s += loops_header;
  s += '\n';
  const Physics& ph = rec.config.physics;
  for (const auto& l : rec.loops) {
    text::CsvLine line(s);
    line << l.t << revolutions_of(ph, l.t) << l.ring << l.M << l.length << l.area << l.max_turning * rad_to_deg
         << l.max_segment_dx;
    line.end();
  }
  return s;
}

// A CSV file of samples: its preamble, the header line, the rows of every sample in turn.
template <class Sample, class Rows>
std::string with_rows(std::string preamble, const std::string& header, const std::vector<Sample>& samples, Rows rows) {
  preamble += header + "\n";
  for (const Sample& s : samples) preamble += rows(s);
  return preamble;
}

// C_M(0) per (ring, M): the row at the earliest time.
std::map<std::pair<std::size_t, std::size_t>, const CirculationRow*> initial_rows(const RunRecord& rec) {
  std::map<std::pair<std::size_t, std::size_t>, const CirculationRow*> first;
  for (const auto& c : rec.circulation) {
    auto& slot = first[{c.ring, c.M}];
    if (!slot || c.t < slot->t) slot = &c;
  }
  return first;
}

}  // namespace

nlohmann::json summary_json(const RunRecord& rec, const Provenance& prov) {
  const Physics& ph = rec.config.physics;
  auto first = initial_rows(rec);
  auto e_m = nlohmann::json::array();
  for (const auto& c : rec.circulation) {
    const CirculationRow* c0 = first[{c.ring, c.M}];
    if (c0 == &c) continue;  // the t = 0 row: e_M = 0 by definition
    e_m.push_back({{"t", c.t},
                   {"revolutions", revolutions_of(ph, c.t)},
                   {"ring", c.ring},
                   {"M", c.M},
                   {"circulation", c.circulation},
                   {"circulation0", c0->circulation},
                   {"rel_error", c.rel_error}});
  }
  nlohmann::json j = {
      {"format", "kelvin-summary-1"},
      {"case", rec.config.name},
      {"provenance", to_json(prov)},
      {"config_hash", config_hash(rec.config)},
      {"config", config_to_json(rec.config)},
      {"negative_controls", rec.config.controls.any()},
      {"revolution_period", ph.f0 != 0 ? ph.revolution_period() : std::nan("")},
      {"available_energy", rec.available_energy},
      {"max_energy_rel_error", rec.max_energy_rel_error},
      {"e_M", std::move(e_m)},
      {"n_particles", rec.n_particles},
      {"n_tracers", rec.n_tracers},
      {"steps", rec.steps},
      {"wall_seconds", rec.wall_seconds},
      {"steps_per_second", rec.steps_per_second},
      {"resolution_length", rec.resolution_length},
      {"complete", rec.complete},
      {"failure", rec.failure},
      {"signal", rec.signal},
  };
  const StabilityBound sb = stability_bound(rec.config);
  j["stability"] = {{"omega_max", sb.omega_max}, {"dt_max", sb.dt_max}, {"detail", sb.detail}};
  // HPM: u-bar on its grid; SPH: u-bar with its kernel (solver/diagnostics/diagnostics.hpp).
  const std::vector<NoiseRow>& noise_rows = rec.config.method == MethodKind::hpm ? rec.noise : rec.sph_noise;
  if (noise_rows.empty()) {
    j["particle_noise"] = "not computed: free space (the B-spline grid of u-bar is periodic)";
  } else {
    auto noise = nlohmann::json::array();
    for (const auto& n : noise_rows)
      noise.push_back({{"t", n.t},
                       {"revolutions", revolutions_of(ph, n.t)},
                       {"noise_energy", n.noise_energy},
                       {"kinetic", n.kinetic},
                       {"relative", n.noise_energy / n.kinetic}});
    j["particle_noise"] = std::move(noise);
  }
  if (!rec.pv.empty()) {
    auto pv = nlohmann::json::array();
    for (const auto& p : rec.pv) {
      auto loops = nlohmann::json::array();
      for (const auto& l : p.loops)
        loops.push_back({{"ring", l.ring},
                         {"M", l.M},
                         {"stokes_particles", l.stokes_particles},
                         {"stokes_grid", l.stokes_grid},
                         {"stokes_grid_split", l.stokes_grid_split},
                         {"inside", l.inside},
                         {"inside_change", l.inside_change}});
      pv.push_back({{"t", p.t},
                    {"revolutions", p.revolutions},
                    {"q_scale", p.q_scale},
                    {"drift_rms", p.drift_rms},
                    {"drift_max", p.drift_max},
                    {"q2_particles_rel", p.q2_particles_rel},
                    {"q2_grid_rel", p.q2_grid_rel},
                    {"q3_particles_rel", p.q3_particles_rel},
                    {"q3_grid_rel", p.q3_grid_rel},
                    {"qa2_particles_rel", p.qa2_particles_rel},
                    {"qa2_grid_rel", p.qa2_grid_rel},
                    {"loops", std::move(loops)}});
    }
    j["pv"] = std::move(pv);
    j["pv_grid"] = rec.config.pv_grid_resolved();
  }
  return j;
}

RunOutputs render_run_outputs(const RunRecord& rec, const Provenance& prov) {
  RunOutputs o;
  o.diagnostics_csv = render_diagnostics(rec, prov);
  o.circulation_csv = render_circulation(rec, prov);
  o.loops_csv = render_loops(rec, prov);
  if (!rec.pv.empty()) {
    o.pv_csv = with_rows(csv_preamble(rec, prov,
                                      "pv: PV of the mass-weighted velocity u-bar (eq. 3.4), a noise and resolution "
                                      "diagnostic, not the conserved field (patch_pv.csv): its drift at the particles "
                                      "(relative to the PV anomaly scale), generalised enstrophies (Q - Q(0)) / Q(0) "
                                      "of interpolated particle values and of the grid; see solver/diagnostics/pv.hpp"),
                         pv_csv_header(), rec.pv, pv_csv_row);
    o.pv_loops_csv =
        with_rows(csv_preamble(rec, prov,
                               "pv_loops: Stokes check per loop with the u-bar PV, relative mismatches against C_M; "
                               "particles inside each loop; see solver/diagnostics/pv.hpp"),
                  pv_loops_csv_header(), rec.pv, pv_loops_csv_rows);
  }
  if (!rec.patch_pv.empty()) {
    o.patch_pv_csv =
        with_rows(csv_preamble(rec, prov,
                               "patch_pv: PV of the conserved field q = C_cell / (h_o da^2) per label "
                               "cell of the tracer patch, its drift, enstrophies, |X_a| and the two depths "
                               "h_o/|X_a| and hbar; see solver/diagnostics/patch_pv.hpp"),
                  patch_pv_csv_header(), rec.patch_pv, patch_pv_csv_rows);
    o.patch_cells_csv = with_rows(csv_preamble(rec, prov,
                                               "patch_cells: every label cell of the finest patch resolution: "
                                               "circulation, |X_a|, h = h_o/|X_a|, hbar, q, q - q(0)"),
                                  patch_cells_csv_header(), rec.patch_pv, [&](const PatchPvSample& p) {
                                    return patch_cells_csv_rows(p, rec.config.patch.cells);
                                  });
  }
  // NaN and infinities become null (JSON has no such numbers); error_handler replace guards
  // against invalid UTF-8 in strings such as the command line.
  o.summary_json = summary_json(rec, prov).dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
  return o;
}

void write_run_outputs(const std::filesystem::path& dir, const RunRecord& rec, const Provenance& prov) {
  RunOutputs o = render_run_outputs(rec, prov);
  // Snapshots (output.snapshots): DIR/snapshots/<stem>.nc and the gnuplot text files, rendered
  // here too, so a failure to render leaves nothing behind.
  std::vector<std::pair<std::string, std::string>> snapshot_files;
  if (!rec.snapshots.empty()) {
    const SnapshotMeta meta = make_snapshot_meta(rec.config, prov);
    for (const auto& s : rec.snapshots)
      for (auto& f : render_snapshot_files(s, meta)) snapshot_files.push_back(std::move(f));
  }
  const bool created = ensure_directory(dir);
  const std::filesystem::path snap_dir = dir / "snapshots";
  bool snap_created = false;
  std::size_t snaps_written = 0;
  try {
    std::vector<std::pair<std::string, std::string>> files = {{"diagnostics.csv", std::move(o.diagnostics_csv)},
                                                              {"circulation.csv", std::move(o.circulation_csv)},
                                                              {"loops.csv", std::move(o.loops_csv)},
                                                              {"summary.json", std::move(o.summary_json)}};
    if (!o.pv_csv.empty()) {
      files.emplace_back("pv.csv", std::move(o.pv_csv));
      files.emplace_back("pv_loops.csv", std::move(o.pv_loops_csv));
    }
    if (!o.patch_pv_csv.empty()) {
      files.emplace_back("patch_pv.csv", std::move(o.patch_pv_csv));
      files.emplace_back("patch_cells.csv", std::move(o.patch_cells_csv));
    }
    // The snapshots first: once summary.json is there, so is every snapshot of the run.
    if (!snapshot_files.empty()) {
      snap_created = ensure_directory(snap_dir);
      write_files_atomic(snap_dir, snapshot_files);
      snaps_written = snapshot_files.size();
    }
    write_files_atomic(dir, files);
  } catch (...) {
    std::error_code ec;
    for (std::size_t k = 0; k < snaps_written; ++k) std::filesystem::remove(snap_dir / snapshot_files[k].first, ec);
    if (snap_created) std::filesystem::remove(snap_dir, ec);  // only if empty again
    if (created) std::filesystem::remove(dir, ec);            // only if still empty
    throw;
  }
}

std::string format_summary_table(const RunRecord& rec) {
  const RunConfig& cfg = rec.config;
  const Physics& ph = cfg.physics;
  std::ostringstream o;
  o << cfg.name << ": " << to_string(cfg.method) << ", " << rec.n_particles << " particles, " << rec.n_tracers
    << " tracers, " << cfg.integrator << " dt = " << text::number("%g", cfg.dt) << ", " << rec.steps << " steps\n";
  if (cfg.controls.any()) o << "WARNING: negative controls are on: this scheme is deliberately wrong\n";
  o << "max |H(t) - H(0)| / available energy: " << text::number("%.3e", rec.max_energy_rel_error)
    << "   (available energy " << text::number("%.6e", rec.available_energy) << ")\n";
  o << "wall time " << text::number("%.3f", rec.wall_seconds) << " s, " << text::number("%.1f", rec.steps_per_second)
    << " steps/s\n";

  auto first = initial_rows(rec);
  std::set<double> times;
  for (const auto& c : rec.circulation)
    if (first[{c.ring, c.M}] != &c) times.insert(c.t);
  if (first.empty()) {
    o << "no tracer loops\n";
    return o.str();
  }
  std::map<std::tuple<std::size_t, std::size_t, double>, double> e;
  for (const auto& c : rec.circulation) e[{c.ring, c.M, c.t}] = c.rel_error;

  o << "\ne_M = (C_M(t) - C_M(0)) / C_M(0)\n";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%4s %8s %14s", "ring", "M", "C_M(0)");
  o << buf;
  for (double t : times) {
    std::string h =
        ph.f0 != 0 ? "T=" + text::number("%g", revolutions_of(ph, t)) + " rev" : "t=" + text::number("%g", t);
    std::snprintf(buf, sizeof buf, " %12s", h.c_str());
    o << buf;
  }
  o << '\n';
  for (const auto& [key, row] : first) {
    std::snprintf(buf, sizeof buf, "%4zu %8zu %14.6e", key.first, key.second, row->circulation);
    o << buf;
    for (double t : times) {
      auto it = e.find({key.first, key.second, t});
      if (it == e.end())
        std::snprintf(buf, sizeof buf, " %12s", "-");
      else
        std::snprintf(buf, sizeof buf, " %12.3e", it->second);
      o << buf;
    }
    o << '\n';
  }
  return o.str();
}

}  // namespace kelvin
