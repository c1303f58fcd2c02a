// Context defaults and cross-field rules of a case, on the keys a document (or a typed
// configuration) gave. See config_io.hpp.
#include "io/config_internal.hpp"
#include "solver/diagnostics/stability.hpp"
#include "solver/loops/adapted.hpp"
#include "solver/sph/kernels.hpp"
#include "solver/time/integrators.hpp"

#include <algorithm>
#include <filesystem>

namespace kelvin {
namespace config_internal {
std::string default_name(std::string_view source) {
  std::string stem = std::filesystem::path(std::string(source)).stem().string();
  if (stem.empty() || utf8_length(stem) > 200) return "case";
  for (char c : stem)
    if (static_cast<unsigned char>(c) < 0x20) return "case";
  if (!valid_utf8(stem)) return "case";
  return stem;
}

void resolve(Walk& w, const Reader& rd) {
  RunConfig& c = w.cfg;
  const std::string& src = rd.source();
  auto node_of = [&](const std::string& k) -> const toml::node* {
    auto it = w.seen.find(k);
    return it == w.seen.end() ? nullptr : it->second;
  };
  auto fail_at = [&](const std::string& k, const std::string& msg) {
    const toml::node* n = node_of(k);
    throw ConfigError((n ? rd.where(n) : src) + ": " + msg);
  };

  // Context-dependent defaults.
  if (!w.seen.count("case.name")) c.name = default_name(src);
  if (!w.seen.count("domain.origin")) c.physics.x0 = c.physics.y0 = -c.physics.L / 2;
  if (!w.seen.count("initial.centres")) {
    if (c.initial.kind == InitialKind::gaussian_vortex)
      c.initial.centres = {{0.0, 0.0}};
    else
      c.initial.centres = InitialOptions{}.centres;
  }

  const std::string method = std::string(to_string(c.method));
  const std::string kind = std::string(to_string(c.initial.kind));
  const std::string boundary = c.physics.periodic ? "periodic" : "free";

  // Method and domain.
  if (c.method == MethodKind::hpm && !c.physics.periodic)
    fail_at("domain.boundary",
            "method.name = \"hpm\" requires domain.boundary = \"periodic\" (HPM smooths on a "
            "periodic FFT grid); got \"free\" (use method.name = \"sph\" for the unbounded plane)");
  if (c.method == MethodKind::sph && c.physics.periodic) {
    const double hs = c.sph.h_factor * c.physics.L / c.n_side;
    const double reach = sph::kernel_support(c.sph.kernel);
    if (!(reach * hs < c.physics.L / 2)) {
      fail_at("sph.h_factor",
              "sph.h_factor = " + fmt_num(c.sph.h_factor) + " gives an SPH kernel support " + fmt_num(reach) +
                  " hs = " + fmt_num(reach * hs) + " (hs = h_factor L/particles.n = " + fmt_num(hs) +
                  ") which is not below L/2 = " + fmt_num(c.physics.L / 2) +
                  ", as the periodic minimum-image sum requires: lower sph.h_factor or raise particles.n");
    }
  }
  if (c.pv_grid > 0 && c.pv_grid < 4)
    fail_at("output.pv_grid", "output.pv_grid = " + std::to_string(c.pv_grid) +
                                  " is out of range: 0 (the HPM grid) or at least 4 nodes per side");
  // The alias controls.grid_gradient_force = true stands for controls.grid_gradient = "centred".
  if (const toml::node* n = node_of("controls.grid_gradient_force"); n && n->value_or(false)) {
    if (c.controls.grid_gradient == GridGradient::spectral)
      fail_at("controls.grid_gradient_force",
              "controls.grid_gradient_force = true (an alias of controls.grid_gradient = \"centred\") conflicts "
              "with controls.grid_gradient = \"spectral\": set only controls.grid_gradient");
    c.controls.grid_gradient = GridGradient::centred;
  }
  if (c.controls.grid_gradient != GridGradient::off && c.method != MethodKind::hpm) {
    const std::string k = node_of("controls.grid_gradient") ? "controls.grid_gradient" : "controls.grid_gradient_force";
    fail_at(k, k + " (a grid-gradient force, \"" +
                   std::string(c.controls.grid_gradient == GridGradient::centred ? "centred" : "spectral") +
                   "\") requires method.name = \"hpm\" (it breaks the HPM force); got \"" + method + "\"");
  }
  if (c.sph.viscous() && c.method != MethodKind::sph)
    fail_at(c.sph.viscosity_alpha != 0 ? "sph.viscosity_alpha" : "sph.viscosity_beta",
            "artificial viscosity (sph.viscosity_alpha, sph.viscosity_beta) requires method.name = \"sph\"");
  if (c.sph.xsph_eps != 0.0 && c.method != MethodKind::sph)
    fail_at("sph.xsph_eps", "sph.xsph_eps = " + fmt_num(c.sph.xsph_eps) +
                                " (XSPH) requires method.name = \"sph\"; got \"" + method + "\" (use 0)");
  if (c.sph.xsph_eps != 0.0 && c.integrator == "rk4")
    fail_at("sph.xsph_eps", "sph.xsph_eps = " + fmt_num(c.sph.xsph_eps) +
                                " (XSPH) moves the positions inside the drift sub-flow, which time.integrator = \"rk4\" "
                                "does not have: use \"strang\", \"yoshida\" or \"verlet\"");
  if (c.controls.tracers_follow_mean_velocity && c.method != MethodKind::hpm)
    fail_at("controls.tracers_follow_mean_velocity",
            "controls.tracers_follow_mean_velocity = true requires method.name = \"hpm\" (u-bar is spread on the "
            "HPM grid); got \"" +
                method + "\"");
  if (c.controls.force_kernel_scale != 1.0 && c.method != MethodKind::hpm)
    fail_at("controls.force_kernel_scale",
            "controls.force_kernel_scale = " + fmt_num(c.controls.force_kernel_scale) +
                " requires method.name = \"hpm\" (it breaks the HPM force's B-spline pair); got \"" + method +
                "\" (use 1 for SPH)");
  if (c.controls.force_kernel_scale != 1.0 && c.controls.grid_gradient != GridGradient::off)
    fail_at("controls.force_kernel_scale",
            "controls.force_kernel_scale = " + fmt_num(c.controls.force_kernel_scale) +
                " cannot be combined with a grid-gradient force (controls.grid_gradient = \"" +
                std::string(c.controls.grid_gradient == GridGradient::centred ? "centred" : "spectral") +
                "\"): both replace the HPM force; choose one");

  // Initial condition.
  if ((c.initial.kind == InitialKind::two_vortex || c.initial.kind == InitialKind::gaussian_vortex) &&
      c.physics.f0 == 0 && c.initial.balance_f0 == 0)
    fail_at("physics.f0", "initial.kind = \"" + kind +
                              "\" requires physics.f0 != 0 (the vortices are in quasi-geostrophic balance, "
                              "u = (c0/f0) J grad h) or initial.balance_f0 != 0; got physics.f0 = 0");
  if ((c.initial.kind == InitialKind::two_vortex || c.initial.kind == InitialKind::gaussian_vortex ||
       c.initial.kind == InitialKind::wave) &&
      !c.physics.periodic)
    fail_at("domain.boundary", "initial.kind = \"" + kind +
                                   "\" requires domain.boundary = \"periodic\" (its depth is a Fourier series on "
                                   "the periodic square); got \"free\" (use \"taylor_green\" or \"rest\" there)");
  if (c.initial.kind == InitialKind::wave) {
    if (!(std::abs(c.initial.amplitude) < c.physics.H))
      fail_at("initial.amplitude", "initial.amplitude = " + fmt_num(c.initial.amplitude) +
                                       " must satisfy |amplitude| < physics.H = " + fmt_num(c.physics.H) +
                                       " for initial.kind = \"wave\" (the depth must stay positive)");
    if (c.initial.mode[0] == 0 && c.initial.mode[1] == 0)
      fail_at("initial.mode",
              "initial.mode = [0, 0] is not a wave: give a non-zero wavenumber index for initial.kind = \"wave\"");
  }

  // Rings.
  for (std::size_t i = 0; i < c.rings.size(); ++i) {
    RingSpec& r = c.rings[i];
    const RingSeen& rs = w.rings[i];
    const std::string p = "rings[" + std::to_string(i) + "]";
    const std::string at = rd.where(rs.node);
    if (r.shape == RingShape::polyline) {
      if (!rs.keys.count("points")) throw ConfigError(at + ": " + p + ".points is required for shape = \"polyline\"");
      if (rs.keys.count("radius") || rs.keys.count("centre"))
        throw ConfigError(at + ": " + p + "." + (rs.keys.count("radius") ? "radius" : "centre") +
                          " is only for shape = \"circle\"; a polyline is given by " + p + ".points");
      if (r.points.size() < 3)
        throw ConfigError(at + ": " + p + ".points has " + std::to_string(r.points.size()) +
                          " vertices: a closed polyline needs at least 3");
      for (std::size_t j = 0; j < r.points.size(); ++j) {
        const auto& a = r.points[j];
        const auto& b = r.points[(j + 1) % r.points.size()];
        if (a == b)
          throw ConfigError(at + ": " + p + ".points[" + std::to_string(j) +
                            "] and its successor coincide: "
                            "consecutive vertices must differ");
      }
    } else if (rs.keys.count("points")) {
      throw ConfigError(at + ": " + p + ".points is only for shape = \"polyline\" (this ring is a circle)");
    }
    if (r.adapted) {  // docs/method.md section 5.2
      if (!rs.keys.count("density"))
        throw ConfigError(at + ": " + p + ".density is required for parametrisation = \"adapted\" (make it with `kelvin adapt`)");
      const std::string why = density_problem(r.density);
      if (!why.empty()) throw ConfigError(at + ": " + p + ".density " + why);
    } else if (rs.keys.count("density")) {
      throw ConfigError(at + ": " + p + ".density is only for parametrisation = \"adapted\" (this ring is uniform)");
    }
    if (!rs.keys.count("sample_M")) r.sample_M = {r.M};
    std::sort(r.sample_M.begin(), r.sample_M.end());
    for (std::size_t j = 0; j < r.sample_M.size(); ++j) {
      if (j > 0 && r.sample_M[j] == r.sample_M[j - 1])
        throw ConfigError(at + ": " + p + ".sample_M lists " + std::to_string(r.sample_M[j]) + " twice");
      if (r.M % r.sample_M[j] != 0)
        throw ConfigError(at + ": " + p + ".sample_M = " + std::to_string(r.sample_M[j]) + " does not divide " + p +
                          ".M = " + std::to_string(r.M) +
                          ": each sample_M must divide M (the loop is sub-sampled every M/sample_M-th tracer)");
    }
  }

  // Tracer patch.
  if (c.patch.cells == 0) {
    if (!c.patch.sample_cells.empty())
      fail_at("patch.sample_cells", "patch.sample_cells is given but patch.cells = 0 (no patch): set patch.cells >= 1");
  } else {
    if (c.patch.sample_cells.empty()) c.patch.sample_cells = {c.patch.cells};
    std::sort(c.patch.sample_cells.begin(), c.patch.sample_cells.end());
    for (std::size_t j = 0; j < c.patch.sample_cells.size(); ++j) {
      const std::size_t s = c.patch.sample_cells[j];
      if (j > 0 && s == c.patch.sample_cells[j - 1])
        fail_at("patch.sample_cells", "patch.sample_cells lists " + std::to_string(s) + " twice");
      if (c.patch.cells % s != 0)
        fail_at("patch.sample_cells",
                "patch.sample_cells = " + std::to_string(s) +
                    " does not divide patch.cells = " + std::to_string(c.patch.cells) +
                    ": each must divide it (the lattice is sub-sampled every cells/sample_cells-th node)");
    }
  }

  // Output times.
  if (w.revolutions && w.times)
    throw ConfigError(src + ": output.revolutions and output.times are both given: give exactly one of them");
  if (!w.revolutions && !w.times)
    throw ConfigError(src +
                      ": output: give exactly one of output.revolutions (in revolutions 4*pi/f0) or "
                      "output.times (in time units)");
  const std::string out_key = w.revolutions ? "output.revolutions" : "output.times";
  const std::vector<double>& given = w.revolutions ? *w.revolutions : *w.times;
  if (w.revolutions && c.physics.f0 == 0)
    fail_at(out_key,
            "output.revolutions requires physics.f0 != 0 (a revolution lasts 4*pi/f0); "
            "give output.times instead");
  const double scale = w.revolutions ? c.physics.revolution_period() : 1.0;
  c.output_times.clear();
  for (std::size_t j = 0; j < given.size(); ++j) {
    const std::string nj = out_key + "[" + std::to_string(j) + "] = " + fmt_num(given[j]);
    if (j > 0 && !(given[j] > given[j - 1]))
      fail_at(out_key, out_key + " must be strictly increasing: " + nj + " follows " + fmt_num(given[j - 1]));
    const double t = given[j] * scale;
    const double steps = t / c.dt;
    const double k = std::round(steps);
    if (!std::isfinite(t) || !(k >= 1) || std::abs(t - k * c.dt) > whole_step_tolerance * t)
      fail_at(out_key, nj + (w.revolutions ? " (t = " + fmt_num(t) + ")" : "") +
                           " is not a whole number of steps of time.dt = " + fmt_num(c.dt) + " (" + fmt_num(steps) +
                           " steps; must be a positive integer to 1e-9 relative)");
    if (k > max_steps)
      fail_at(out_key, nj + " needs " + fmt_num(k) + " steps of time.dt = " + fmt_num(c.dt) + ": at most " +
                           fmt_num(max_steps) + " steps are allowed");
    c.output_times.push_back(t);
  }
  // Snapshots: in the unit of the output times, each one of them.
  for (std::size_t j = 0; j < c.snapshot_times.size(); ++j) {
    const double t = c.snapshot_times[j] * scale;
    const bool found = std::any_of(c.output_times.begin(), c.output_times.end(), [&](double o) {
      return std::abs(o - t) <= whole_step_tolerance * std::max(1.0, o);
    });
    if (!found)
      fail_at("output.snapshots", "output.snapshots[" + std::to_string(j) + "] = " + fmt_num(c.snapshot_times[j]) +
                                      " is not one of the output times (" + out_key + ")");
    c.snapshot_times[j] = t;
  }
  if (!c.snapshot_times.empty() && !c.physics.periodic)
    fail_at("output.snapshots", "output.snapshots needs a periodic domain (the gridded fields are periodic)");
}

}  // namespace config_internal
}  // namespace kelvin
