// pv.csv, pv_loops.csv, patch_pv.csv and patch_cells.csv: the rows of the PV diagnostics
// (solver/diagnostics/pv.hpp, patch_pv.hpp) as text. See pv_csv.hpp.
#include "io/pv_csv.hpp"

#include <cmath>
#include <string>

#include "io/text.hpp"

namespace kelvin {

namespace {

struct Column {
  const char* name;
  double PvSample::*field;
};
constexpr Column kColumns[] = {
    {"t", &PvSample::t},
    {"revolutions", &PvSample::revolutions},
    {"q_background", &PvSample::q_background},
    {"q_scale", &PvSample::q_scale},
    {"q_min", &PvSample::q_min},
    {"q_max", &PvSample::q_max},
    {"h_min", &PvSample::h_min},
    {"drift_rms", &PvSample::drift_rms},
    {"drift_max", &PvSample::drift_max},
    {"drift_rms_abs", &PvSample::drift_rms_abs},
    {"drift_max_abs", &PvSample::drift_max_abs},
    {"q2_particles", &PvSample::q2_particles},
    {"q2_grid", &PvSample::q2_grid},
    {"q3_particles", &PvSample::q3_particles},
    {"q3_grid", &PvSample::q3_grid},
    {"qa2_particles", &PvSample::qa2_particles},
    {"qa2_grid", &PvSample::qa2_grid},
    {"q2_particles_rel", &PvSample::q2_particles_rel},
    {"q2_grid_rel", &PvSample::q2_grid_rel},
    {"q3_particles_rel", &PvSample::q3_particles_rel},
    {"q3_grid_rel", &PvSample::q3_grid_rel},
    {"qa2_particles_rel", &PvSample::qa2_particles_rel},
    {"qa2_grid_rel", &PvSample::qa2_grid_rel},
};
}  // namespace

std::string pv_csv_header() {
  std::string s;
  for (const auto& c : kColumns) {
    if (!s.empty()) s += ',';
    s += c.name;
  }
  return s;
}

// Every number exact, NaN and infinities spelled the same on every platform (text::CsvLine).
std::string pv_csv_row(const PvSample& smp) {
  std::string s;
  text::CsvLine line(s);
  for (const auto& c : kColumns) line << smp.*(c.field);
  line.end();
  return s;
}

std::string pv_loops_csv_header() {
  return "t,revolutions,ring,M,circulation,area,particle_sum,particle_sum_now,grid_sum,grid_zeta,"
         "grid_area,stokes_particles,stokes_grid,stokes_grid_split,inside,inside_change,grid_inside";
}

std::string pv_loops_csv_rows(const PvSample& smp) {
  std::string s;
  for (const auto& l : smp.loops) {
    text::CsvLine line(s);
    line << smp.t << smp.revolutions << l.ring << l.M;
    for (double x : {l.circulation, l.area, l.particle_sum, l.particle_sum_now, l.grid_sum, l.grid_zeta, l.grid_area,
                     l.stokes_particles, l.stokes_grid, l.stokes_grid_split})
      line << x;
    if (l.computable)
      line << l.inside << l.inside_change << l.grid_inside;
    else
      line << NAN << NAN << NAN;  // past the inside test's limits (pv.hpp)
    line.end();
  }
  return s;
}

std::string patch_pv_csv_header() {
  return "t,revolutions,cells,da,boundary_circulation,cells_circulation,closure_abs_sum,q_background,q_scale,"
         "q_min,q_max,drift_rms,drift_max,drift_rms_abs,drift_max_abs,jacobian_min,jacobian_max,folded,"
         "q2,q3,qa2,q2_rel,q3_rel,qa2_rel,depth_scale,depth_diff_mean,depth_diff_rms,depth_diff_max";
}

std::string patch_pv_csv_rows(const PatchPvSample& s) {
  std::string o;
  for (const PatchPvRow& r : s.rows) {
    text::CsvLine line(o);
    line << r.t << r.revolutions << r.cells;
    for (double x :
         {r.da, r.boundary_circulation, r.cells_circulation, r.closure_abs_sum, r.q_background, r.q_scale, r.q_min,
          r.q_max, r.drift_rms, r.drift_max, r.drift_rms_abs, r.drift_max_abs, r.jacobian_min, r.jacobian_max})
      line << x;
    line << r.folded;
    for (double x : {r.q2, r.q3, r.qa2, r.q2_rel, r.q3_rel, r.qa2_rel, r.depth_scale, r.depth_diff_mean,
                     r.depth_diff_rms, r.depth_diff_max})
      line << x;
    line.end();
  }
  return o;
}

std::string patch_cells_csv_header() { return "t,i,j,circulation,jacobian,h,hbar,q,dq"; }

std::string patch_cells_csv_rows(const PatchPvSample& s, std::size_t c) {
  std::string o;
  const PatchPvCells& f = s.finest;
  if (f.q.size() != c * c) return o;
  for (std::size_t i = 0; i < c; ++i)
    for (std::size_t j = 0; j < c; ++j) {
      const std::size_t k = i * c + j;
      text::CsvLine line(o);
      line << s.t << i << j;
      for (double x : {f.circulation[k], f.jacobian[k], f.h[k], f.hbar[k], f.q[k], f.dq[k]}) line << x;
      line.end();
    }
  return o;
}

}  // namespace kelvin
