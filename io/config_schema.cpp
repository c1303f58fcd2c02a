// The key table: every case key with its type, default, unit, range, doc and accessors;
// its look-ups and `kelvin keys`. The case-file format is described in config_io.hpp.
#include "io/config_internal.hpp"
#include "io/text.hpp"
#include "solver/diagnostics/stability.hpp"
#include "solver/sph/kernels.hpp"
#include "solver/time/integrators.hpp"

#include <algorithm>
#include <numbers>
#include <sstream>

namespace kelvin {
namespace config_internal {
namespace {

Range any() { return {}; }
Range gt(double lo) { return {lo, inf, true, false}; }
Range ge(double lo) { return {lo, inf, false, false}; }
Range in(double lo, double hi) { return {lo, hi, false, false}; }

}  // namespace


nlohmann::json pair_json(double a, double b) { return nlohmann::json::array({a, b}); }
nlohmann::json pairs_json(const std::vector<Pair>& v) {
  auto j = nlohmann::json::array();
  for (const auto& p : v) j.push_back(pair_json(p[0], p[1]));
  return j;
}
Pair to_pair(const std::vector<double>& v) { return {v[0], v[1]}; }

// The integrator names come from the registry, so a new scheme is a valid key value at once.
const std::vector<std::string> k_integrators = [] {
  std::vector<std::string> names;
  for (const auto& it : integrator_registry()) names.emplace_back(it.name);
  return names;
}();

// time.integrator: the choices and their documentation from the registry, so that a scheme
// kept as a negative control is listed with its label.
std::vector<std::string_view> integrator_choices() {
  std::vector<std::string_view> out;
  for (const auto& it : integrator_registry()) out.push_back(it.name);
  return out;
}
const std::string k_integrator_doc = [] {
  std::string doc = "The time integrator (solver/time/integrators.hpp):";
  for (const auto& it : integrator_registry())
    doc += " \"" + std::string(it.name) + "\": " + std::string(it.description) + (it.control ? "" : ".") +
           (it.control ? " (never for a real result)." : "");
  return doc;
}();

constexpr std::string_view control_doc_1 =
    "DELIBERATELY WRONG negative control (docs/method.md section 7 item 1): HPM force from a grid gradient "
    "interpolated to the particles instead of the analytic gradient of the interpolant: \"centred\" (centred "
    "differences of the smoothed grid depth g) or \"spectral\" (its exact spectral gradient i k g_hat; subtle: "
    "circulation changes only slightly); the initial velocity is balanced with the same gradient. \"off\": the "
    "correct force. Never for a real result.";
constexpr std::string_view control_doc_1_alias =
    "Alias of controls.grid_gradient: true means controls.grid_gradient = \"centred\" (DELIBERATELY WRONG, "
    "docs/method.md section 7 item 1); false leaves controls.grid_gradient as given.";
constexpr std::string_view control_doc_5 =
    "DELIBERATELY WRONG negative control (docs/method.md section 7 item 5): HPM tracers advected with the "
    "mass-weighted particle velocity u-bar(X) of eq. 3.4 (interpolated gridded momentum over interpolated "
    "gridded depth) instead of their own ODE (eq. 4.1); their velocities are set to u-bar, so C_M is computed "
    "from it. Never for a real result.";
constexpr std::string_view control_doc_6 =
    "DELIBERATELY WRONG negative control (docs/method.md section 7 item 6) unless 1: HPM interpolates and "
    "differentiates the smoothed depth with the B-spline of width scale dx (normalised by scale^-2) while it "
    "spreads with width dx, so the force is no longer -grad H (energy not conserved; circulation still is). "
    "1: the correct pair. Never for a real result.";
constexpr std::string_view control_doc_2 =
    "DELIBERATELY WRONG negative control (docs/method.md section 7 item 2): Coriolis applied explicitly inside the kick "
    "instead of exactly in the drift-rotate flow. Never for a real result.";
constexpr std::string_view control_doc_3 =
    "DELIBERATELY WRONG negative control (docs/method.md section 7 item 3): circulation from u alone, without the "
    "(f0/2) J X rotation term. Never for a real result.";
constexpr std::string_view control_doc_4 =
    "DELIBERATELY WRONG negative control (docs/method.md section 7 item 4): tracer positions wrapped into the box "
    "instead of kept unwrapped. Never for a real result.";

// The table is kept as written: one key per entry, its fields in the order of struct Key.
// clang-format off
const std::vector<Key>& schema() {
  static const std::vector<Key> keys = {
      {"case", "name", Type::string, "file name stem", "-", any(), {},
       "Label of the run in tables and file headers.",
       [](RunConfig& c, const Value& v) { c.name = v.str; },
       [](const RunConfig& c) -> nlohmann::json { return c.name; }},

      {"domain", "L", Type::real, "2*pi", "length", gt(0), {},
       "Side of the square domain.",
       [](RunConfig& c, const Value& v) { c.physics.L = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.physics.L; }},
      {"domain", "origin", Type::real_pair, "[-L/2, -L/2]", "length", any(), {},
       "Lower-left corner [x0, y0]; the domain is [x0, x0 + L) x [y0, y0 + L).",
       [](RunConfig& c, const Value& v) { c.physics.x0 = v.reals[0]; c.physics.y0 = v.reals[1]; },
       [](const RunConfig& c) { return pair_json(c.physics.x0, c.physics.y0); }},
      {"domain", "boundary", Type::choice, "\"periodic\"", "-", any(), {"periodic", "free"},
       "Doubly periodic square, or the unbounded plane (free; SPH only).",
       [](RunConfig& c, const Value& v) { c.physics.periodic = v.str == "periodic"; },
       [](const RunConfig& c) -> nlohmann::json { return c.physics.periodic ? "periodic" : "free"; }},

      {"physics", "f0", Type::real, "2*pi", "1/time", any(), {},
       "Coriolis parameter; the plane rotates at f0/2, one revolution lasts 4*pi/|f0|.",
       [](RunConfig& c, const Value& v) { c.physics.f0 = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.physics.f0; }},
      {"physics", "c0", Type::real, "4*pi*pi", "length/time^2", gt(0), {},
       "Gravity in depth units: pressure force -c0 grad h.",
       [](RunConfig& c, const Value& v) { c.physics.c0 = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.physics.c0; }},
      {"physics", "H", Type::real, "1", "length", gt(0), {},
       "Mean depth.",
       [](RunConfig& c, const Value& v) { c.physics.H = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.physics.H; }},

      {"particles", "n", Type::integer, "128", "particles per side", in(2, 8192), {},
       "Massive particles on an n x n cell-centred lattice, X = x0 + (i + 1/2) L/n.",
       [](RunConfig& c, const Value& v) { c.n_side = static_cast<int>(v.integer); },
       [](const RunConfig& c) -> nlohmann::json { return c.n_side; }},

      {"method", "name", Type::choice, "\"hpm\"", "-", any(), {"hpm", "sph"},
       "Particle method: Hamiltonian particle-mesh (periodic only) or SPH.",
       [](RunConfig& c, const Value& v) { c.method = v.str == "hpm" ? MethodKind::hpm : MethodKind::sph; },
       [](const RunConfig& c) -> nlohmann::json { return to_string(c.method); }},

      {"hpm", "grid", Type::integer, "32", "nodes per side", in(4, 8192), {},
       "HPM grid of grid x grid nodes, spacing dx = L/grid, a node on the domain corner.",
       [](RunConfig& c, const Value& v) { c.hpm.grid = static_cast<int>(v.integer); },
       [](const RunConfig& c) -> nlohmann::json { return c.hpm.grid; }},
      {"hpm", "alpha", Type::real, "2", "dx", ge(0), {},
       "Smoothing length alpha of S = (1 - alpha^2 Laplacian)^-1; 0 means no smoothing.",
       [](RunConfig& c, const Value& v) { c.hpm.alpha_dx = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.hpm.alpha_dx; }},
      {"hpm", "sort_every", Type::integer, "50", "steps", in(0, 1000000), {},
       "Steps between sorts of the massive particles by grid cell (the spread's locality; results "
       "change at round-off level only); 0 keeps the lattice order. Snapshots list particles in lattice order.",
       [](RunConfig& c, const Value& v) { c.hpm.sort_every = static_cast<int>(v.integer); },
       [](const RunConfig& c) -> nlohmann::json { return c.hpm.sort_every; }},

      {"sph", "kernel", Type::choice, "\"wendland_c2\"", "-", any(), {"wendland_c2", "cubic_spline", "gaussian", "gaussian_c2"},
       "Radial SPH kernel; support 2 hs (Wendland C2, cubic spline) or truncated at 3 hs (Gaussian: shifted to "
       "zero there, its force jumps at the cut-off; gaussian_c2: cut off with W, W' and W'' zero at 3 hs, "
       "solver/sph/kernels.hpp).",
       [](RunConfig& c, const Value& v) {
         c.sph.kernel = v.str == "wendland_c2"    ? SphKernelKind::wendland_c2
                        : v.str == "cubic_spline" ? SphKernelKind::cubic_spline
                        : v.str == "gaussian"     ? SphKernelKind::gaussian
                                                  : SphKernelKind::gaussian_c2;
       },
       [](const RunConfig& c) -> nlohmann::json { return to_string(c.sph.kernel); }},
      {"sph", "h_factor", Type::real, "1.3", "lattice spacing L/n", gt(0), {},
       "Smoothing length hs = h_factor L/n; periodic: the support must stay below L/2.",
       [](RunConfig& c, const Value& v) { c.sph.h_factor = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.sph.h_factor; }},
      {"sph", "viscosity_alpha", Type::real, "0", "-", ge(0), {},
       "Monaghan's artificial viscosity, linear term: Pi_ij = (-alpha c mu_ij + beta mu_ij^2) / h_ij for "
       "approaching pairs (mu_ij = hs u_ij.x_ij / (r^2 + 0.01 hs^2), c = sqrt(c0 h_ij), h_ij the mean depth), "
       "du_i/dt += -sum_j m_j Pi_ij grad W; applied as a forward-Euler kick V(dt/2) on each side of the "
       "integrator's step (solver/sph/sph_model.hpp). Breaks the Hamiltonian structure: energy and "
       "circulation are no longer conserved. 0 with viscosity_beta 0: none. SPH only. Typical: 1.",
       [](RunConfig& c, const Value& v) { c.sph.viscosity_alpha = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.sph.viscosity_alpha; }},
      {"sph", "viscosity_beta", Type::real, "0", "-", ge(0), {},
       "Monaghan's artificial viscosity, quadratic term beta (see sph.viscosity_alpha). Typical: 2 alpha.",
       [](RunConfig& c, const Value& v) { c.sph.viscosity_beta = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.sph.viscosity_beta; }},
      {"sph", "xsph_eps", Type::real, "0", "-", in(0, 1), {},
       "XSPH (paper section 3, footnote 1; Monaghan 1989): particles drift with (1 - eps) u_k + eps u-bar(X_k), "
       "u-bar the mass-weighted velocity of eq. 3.4 with the SPH kernel; eps = 1 is the paper's advection with "
       "u-bar, 0 plain SPH. The drift is taken by the midpoint rule inside R (solver/time/integrators.cpp). Not "
       "Hamiltonian for eps > 0. SPH only; not with the rk4 integrator.",
       [](RunConfig& c, const Value& v) { c.sph.xsph_eps = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.sph.xsph_eps; }},
      {"sph", "xsph_loop", Type::choice, "\"momentum\"", "-", any(), {"momentum", "drift", "interpolated"},
       "Under XSPH, the loop's tracers: momentum (they move like particles; C_M of their own velocity u), drift "
       "(they move like particles; C_M of the drift velocity (1 - eps) u + eps u-bar) or interpolated (they "
       "follow eq. 4.1, X' = u, the field whose circulation the paper's section 4 conserves; C_M of u).",
       [](RunConfig& c, const Value& v) {
         c.sph.xsph_loop = v.str == "drift"          ? XsphLoop::drift
                           : v.str == "interpolated" ? XsphLoop::interpolated
                                                     : XsphLoop::momentum;
       },
       [](const RunConfig& c) -> nlohmann::json {
         return c.sph.xsph_loop == XsphLoop::drift          ? "drift"
                : c.sph.xsph_loop == XsphLoop::interpolated ? "interpolated"
                                                            : "momentum";
       }},

      {"initial", "kind", Type::choice, "\"two_vortex\"", "-", any(),
       {"two_vortex", "gaussian_vortex", "wave", "taylor_green", "rest"},
       "Initial condition: PV vortices in QG balance (docs/method.md section 6), a plane inertia-gravity wave, "
       "a Taylor-Green velocity field on uniform depth, or fluid at rest.",
       [](RunConfig& c, const Value& v) {
         c.initial.kind = v.str == "two_vortex"        ? InitialKind::two_vortex
                          : v.str == "gaussian_vortex" ? InitialKind::gaussian_vortex
                          : v.str == "wave"            ? InitialKind::wave
                          : v.str == "taylor_green"    ? InitialKind::taylor_green
                                                       : InitialKind::rest;
       },
       [](const RunConfig& c) -> nlohmann::json { return to_string(c.initial.kind); }},
      {"initial", "q_amp", Type::real, "0.25", "f0 (PV units)", any(), {},
       "Vortices: PV anomaly q' = q_amp f0 sum_v G(x - c_v), G a periodised Gaussian of peak 1.",
       [](RunConfig& c, const Value& v) { c.initial.q_amp = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.initial.q_amp; }},
      {"initial", "sigma", Type::real, "0.5", "length", gt(0), {},
       "Vortices: width of the Gaussian G.",
       [](RunConfig& c, const Value& v) { c.initial.sigma = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.initial.sigma; }},
      {"initial", "centres", Type::pair_list, "[[-0.8, 0], [0.8, 0]] (two_vortex); [[0, 0]] (gaussian_vortex)",
       "length", any(), {},
       "Vortices: centres c_v as [[x, y], ...].",
       [](RunConfig& c, const Value& v) { c.initial.centres = v.pairs; },
       [](const RunConfig& c) { return pairs_json(c.initial.centres); }},
      {"initial", "balance_f0", Type::real, "0", "1/time", any(), {},
       "Vortices: the Coriolis parameter of their QG inversion and geostrophic velocity, u = (c0/balance_f0) J grad h; "
       "0: physics.f0. With physics.f0 = 0 the vortices start out of balance in a non-rotating run.",
       [](RunConfig& c, const Value& v) { c.initial.balance_f0 = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.initial.balance_f0; }},
      {"initial", "amplitude", Type::real, "1e-4", "length", any(), {},
       "Wave: depth h = H + amplitude cos(k . x); |amplitude| < H.",
       [](RunConfig& c, const Value& v) { c.initial.amplitude = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.initial.amplitude; }},
      {"initial", "mode", Type::int_pair, "[1, 0]", "wavenumber index", in(-4096, 4096), {},
       "Wave: k = 2*pi mode / L; not [0, 0].",
       [](RunConfig& c, const Value& v) {
         c.initial.mode = {static_cast<int>(v.ints[0]), static_cast<int>(v.ints[1])};
       },
       [](const RunConfig& c) -> nlohmann::json { return {c.initial.mode[0], c.initial.mode[1]}; }},
      {"initial", "U0", Type::real, "1", "length/time", any(), {},
       "Taylor-Green: u = U0 sin(kx) cos(ky), v = -U0 cos(kx) sin(ky).",
       [](RunConfig& c, const Value& v) { c.initial.U0 = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.initial.U0; }},
      {"initial", "k_mode", Type::integer, "1", "wavenumber index", in(1, 4096), {},
       "Taylor-Green: k = 2*pi k_mode / L.",
       [](RunConfig& c, const Value& v) { c.initial.k_mode = static_cast<int>(v.integer); },
       [](const RunConfig& c) -> nlohmann::json { return c.initial.k_mode; }},
      {"initial", "tracer_velocity", Type::choice, "\"automatic\"", "-", any(), {"automatic", "model", "smooth"},
       "Initial velocity of the tracers (vortex cases): \"model\" the model's own balanced field "
       "(c0/f0) J grad hbar(X, 0), as the massive particles; \"smooth\" the analytic balanced field "
       "(c0/f0) J grad h0(X) of the initial depth (the circulation theorem, paper section 4, holds for any "
       "smooth initial u(X) evolved by eq. 4.1; the SPH depth has a particle-scale ripple that makes the "
       "model's field rough between particles); \"automatic\": smooth for SPH, model for HPM. The wave, "
       "Taylor-Green and rest cases use their analytic field either way.",
       [](RunConfig& c, const Value& v) {
         c.initial.tracer_velocity = v.str == "model"    ? TracerVelocity::model
                                     : v.str == "smooth" ? TracerVelocity::smooth
                                                         : TracerVelocity::automatic;
       },
       [](const RunConfig& c) -> nlohmann::json {
         return c.initial.tracer_velocity == TracerVelocity::model    ? "model"
                : c.initial.tracer_velocity == TracerVelocity::smooth ? "smooth"
                                                                      : "automatic";
       }},

      {"rings", "shape", Type::choice, "\"circle\"", "-", any(), {"circle", "polyline"},
       "Tracer loop: a circle (centre, radius), or a closed polyline through points.",
       nullptr, nullptr,
       [](RingSpec& r, const Value& v) { r.shape = v.str == "circle" ? RingShape::circle : RingShape::polyline; },
       [](const RingSpec& r) -> nlohmann::json { return to_string(r.shape); }},
      {"rings", "centre", Type::real_pair, "[0, 0]", "length", any(), {},
       "Circle: centre [x, y].",
       nullptr, nullptr,
       [](RingSpec& r, const Value& v) { r.centre = to_pair(v.reals); },
       [](const RingSpec& r) -> nlohmann::json {
         return r.shape == RingShape::circle ? pair_json(r.centre[0], r.centre[1]) : nlohmann::json();
       }},
      {"rings", "radius", Type::real, "1", "length", gt(0), {},
       "Circle: radius; tracer m at angle 2*pi*m/M, the first on the +x axis.",
       nullptr, nullptr,
       [](RingSpec& r, const Value& v) { r.radius = v.real; },
       [](const RingSpec& r) -> nlohmann::json {
         return r.shape == RingShape::circle ? nlohmann::json(r.radius) : nlohmann::json();
       }},
      {"rings", "points", Type::pair_list, "none (required for polyline)", "length", any(), {},
       "Polyline: at least 3 vertices [[x, y], ...], closed implicitly.",
       nullptr, nullptr,
       [](RingSpec& r, const Value& v) { r.points = v.pairs; },
       [](const RingSpec& r) -> nlohmann::json {
         return r.shape == RingShape::polyline ? pairs_json(r.points) : nlohmann::json();
       }},
      {"rings", "M", Type::integer, "3200", "tracers", in(3, 10000000), {},
       "Tracers on the ring, evenly spaced.",
       nullptr, nullptr,
       [](RingSpec& r, const Value& v) { r.M = static_cast<std::size_t>(v.integer); },
       [](const RingSpec& r) -> nlohmann::json { return r.M; }},
      {"rings", "sample_M", Type::int_list, "[M]", "tracers", in(3, 10000000), {},
       "Loop resolutions reported (every M/sample_M-th tracer); each divides M; sorted ascending.",
       nullptr, nullptr,
       [](RingSpec& r, const Value& v) { r.sample_M.assign(v.ints.begin(), v.ints.end()); },
       [](const RingSpec& r) -> nlohmann::json { return r.sample_M; }},
      // Label-space adapted loops (docs/method.md section 5.2, solver/loops/adapted.hpp): absent
      // from the resolved JSON for a uniform ring, so a uniform case keeps its config hash.
      {"rings", "parametrisation", Type::choice, "\"uniform\"", "-", any(), {"uniform", "adapted"},
       "Where the tracers sit in the initial loop parameter s: \"uniform\" s_m = 2*pi*m/M, or \"adapted\" "
       "s_m = phi(2*pi*m/M), phi the inverse of Theta(s) = 2*pi int_0^s rho / int rho with rho from "
       "rings[].density (docs/method.md section 5.2; made from a pilot run by `kelvin adapt`).",
       nullptr, nullptr,
       [](RingSpec& r, const Value& v) { r.adapted = v.str == "adapted"; },
       [](const RingSpec& r) -> nlohmann::json { return r.adapted ? nlohmann::json("adapted") : nlohmann::json(); }},
      {"rings", "density", Type::real_list, "none (required for adapted)", "-", any(), {},
       "Adapted ring: the tracer density in s, [a0, a1, b1, ..., aK, bK] for "
       "rho(s) = a0 + sum_k (a_k cos ks + b_k sin ks), K <= 1024; a0 > 0, rho > 0 everywhere (proved on a grid).",
       nullptr, nullptr,
       [](RingSpec& r, const Value& v) { r.density = v.reals; },
       [](const RingSpec& r) -> nlohmann::json { return r.adapted ? nlohmann::json(r.density) : nlohmann::json(); }},

      {"patch", "cells", Type::integer, "0", "cells per side", in(0, 1024), {},
       "Tracer patch (docs/method.md section 4): label cells per side of its finest lattice, "
       "(cells + 1)^2 zero-mass tracers moved like the rings' (patch_pv.csv); 0: no patch.",
       [](RunConfig& c, const Value& v) { c.patch.cells = static_cast<std::size_t>(v.integer); },
       [](const RunConfig& c) -> nlohmann::json { return c.patch.cells; }},
      {"patch", "origin", Type::real_pair, "[-0.5, -0.5]", "length", any(), {},
       "Tracer patch: lower-left corner [a1, a2] of the label square (labels are the positions at t = 0).",
       [](RunConfig& c, const Value& v) { c.patch.origin = to_pair(v.reals); },
       [](const RunConfig& c) { return pair_json(c.patch.origin[0], c.patch.origin[1]); }},
      {"patch", "size", Type::real, "1", "length", gt(0), {},
       "Tracer patch: side of the label square; delta a = size / cells.",
       [](RunConfig& c, const Value& v) { c.patch.size = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.patch.size; }},
      {"patch", "sample_cells", Type::int_list, "[cells]", "cells per side", in(1, 1024), {},
       "Tracer patch: label resolutions reported (every cells/sample_cells-th node); each divides patch.cells.",
       [](RunConfig& c, const Value& v) { c.patch.sample_cells.assign(v.ints.begin(), v.ints.end()); },
       [](const RunConfig& c) -> nlohmann::json { return c.patch.sample_cells; }},

      {"time", "integrator", Type::choice, "\"strang\"", "-", any(), integrator_choices(), k_integrator_doc,
       [](RunConfig& c, const Value& v) { c.integrator = v.str; },
       [](const RunConfig& c) -> nlohmann::json { return c.integrator; }},
      {"time", "dt", Type::real, "0.01", "time", gt(0), {},
       "Time step; refused above the linear stability bound of the method and integrator (solver/diagnostics/stability.hpp), "
       "with a warning above half of it.",
       [](RunConfig& c, const Value& v) { c.dt = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.dt; }},
      {"time", "allow_unstable", Type::boolean, "false", "-", any(), {},
       "Run even when time.dt is above the linear stability bound (for stability experiments).",
       [](RunConfig& c, const Value& v) { c.allow_unstable = v.boolean; },
       [](const RunConfig& c) -> nlohmann::json { return c.allow_unstable; }},

      {"output", "revolutions", Type::real_list, "none (give revolutions or times)", "revolutions (4*pi/f0)",
       gt(0), {},
       "Output times in revolutions; increasing, each a whole number of steps. Exclusive with output.times.",
       nullptr,
       [](const RunConfig&) { return nlohmann::json(); }},  // resolved into output.times
      {"output", "times", Type::real_list, "none (give revolutions or times)", "time", gt(0), {},
       "Output times; increasing, each a whole number of steps of time.dt (to 1e-9 relative).",
       nullptr,
       [](const RunConfig& c) -> nlohmann::json { return c.output_times; }},
      {"output", "diagnostics_every", Type::integer, "1", "steps", in(1, 1000000000), {},
       "Steps between rows of diagnostics.csv (t = 0 and the last step are always written).",
       [](RunConfig& c, const Value& v) { c.diagnostics_every = static_cast<int>(v.integer); },
       [](const RunConfig& c) -> nlohmann::json { return c.diagnostics_every; }},
      {"output", "checkpoint_every", Type::integer, "0", "steps", in(0, 1000000000), {},
       "Steps between checkpoints (OUT/checkpoint.bin, written atomically) that `kelvin run ... --restart` "
       "continues from to a bitwise identical result; 0: none (SIGINT/SIGTERM still write one).",
       [](RunConfig& c, const Value& v) { c.checkpoint_every = static_cast<long>(v.integer); },
       [](const RunConfig& c) -> nlohmann::json { return c.checkpoint_every; }},
      {"output", "snapshots", Type::real_list, "[] (none)", "as the output times", gt(0), {},
       "Times of field snapshots (NetCDF and gnuplot text of depth, velocity, PV, particles and tracers), "
       "in the unit of the output times (revolutions or time); each must be one of the output times.",
       [](RunConfig& c, const Value& v) { c.snapshot_times = v.reals; },
       [](const RunConfig& c) -> nlohmann::json { return c.snapshot_times; }},
      {"output", "snapshot_grid", Type::integer, "128", "nodes per side", in(4, 4096), {},
       "Plotting grid of the snapshots' gridded fields (the particles spread with the cubic B-spline).",
       [](RunConfig& c, const Value& v) { c.snapshot_grid = static_cast<int>(v.integer); },
       [](const RunConfig& c) -> nlohmann::json { return c.snapshot_grid; }},
      {"output", "pv", Type::boolean, "true", "-", any(), {},
       "PV diagnostics of the mass-weighted velocity u-bar (eq. 3.4; a noise and resolution diagnostic, not the "
       "conserved field: see [patch]) at t = 0 and every output time (pv.csv, pv_loops.csv): its drift, "
       "enstrophies, the Stokes check and the particles inside each loop.",
       [](RunConfig& c, const Value& v) { c.pv = v.boolean; },
       [](const RunConfig& c) -> nlohmann::json { return c.pv; }},
      {"output", "pv_grid", Type::integer, "0", "nodes per side", in(0, 8192), {},
       "Grid of the PV diagnostics: 0 (the HPM grid, hpm.grid, also for SPH runs) or at least 4. Periodic domains only.",
       [](RunConfig& c, const Value& v) { c.pv_grid = static_cast<int>(v.integer); },
       [](const RunConfig& c) -> nlohmann::json { return c.pv_grid; }},

      {"controls", "grid_gradient", Type::choice, "\"off\"", "-", any(), {"off", "centred", "spectral"}, control_doc_1,
       [](RunConfig& c, const Value& v) {
         c.controls.grid_gradient = v.str == "centred"  ? GridGradient::centred
                                    : v.str == "spectral" ? GridGradient::spectral
                                                          : GridGradient::off;
       },
       [](const RunConfig& c) -> nlohmann::json {
         return c.controls.grid_gradient == GridGradient::centred    ? "centred"
                : c.controls.grid_gradient == GridGradient::spectral ? "spectral"
                                                                     : "off";
       }},
      // Applied in resolve(), after every other key (an alias must not depend on key order).
      {"controls", "grid_gradient_force", Type::boolean, "false", "-", any(), {}, control_doc_1_alias,
       [](RunConfig&, const Value&) {},
       [](const RunConfig& c) -> nlohmann::json { return c.controls.grid_gradient == GridGradient::centred; }},
      {"controls", "explicit_coriolis", Type::boolean, "false", "-", any(), {}, control_doc_2,
       [](RunConfig& c, const Value& v) { c.controls.explicit_coriolis = v.boolean; },
       [](const RunConfig& c) -> nlohmann::json { return c.controls.explicit_coriolis; }},
      {"controls", "circulation_without_rotation", Type::boolean, "false", "-", any(), {}, control_doc_3,
       [](RunConfig& c, const Value& v) { c.controls.circulation_without_rotation = v.boolean; },
       [](const RunConfig& c) -> nlohmann::json { return c.controls.circulation_without_rotation; }},
      {"controls", "wrap_tracers", Type::boolean, "false", "-", any(), {}, control_doc_4,
       [](RunConfig& c, const Value& v) { c.controls.wrap_tracers = v.boolean; },
       [](const RunConfig& c) -> nlohmann::json { return c.controls.wrap_tracers; }},
      {"controls", "tracers_follow_mean_velocity", Type::boolean, "false", "-", any(), {}, control_doc_5,
       [](RunConfig& c, const Value& v) { c.controls.tracers_follow_mean_velocity = v.boolean; },
       [](const RunConfig& c) -> nlohmann::json { return c.controls.tracers_follow_mean_velocity; }},
      {"controls", "force_kernel_scale", Type::real, "1", "-", in(1, 2), {}, control_doc_6,
       [](RunConfig& c, const Value& v) { c.controls.force_kernel_scale = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.controls.force_kernel_scale; }},
  };
  return keys;
}
// clang-format on

const Key* find_key(std::string_view section, std::string_view name) {
  for (const auto& k : schema())
    if (k.section == section && k.name == name) return &k;
  return nullptr;
}

bool is_section(std::string_view s) {
  for (const auto& k : schema())
    if (k.section == s) return true;
  return false;
}

// Candidate names for suggestions: every top-level dotted key, or, inside [[rings]] number i,
// "rings[i].key".
std::vector<std::string> main_candidates() {
  std::vector<std::string> out;
  for (const auto& k : schema())
    if (k.section != "rings") out.push_back(std::string(k.section) + "." + std::string(k.name));
  return out;
}
std::vector<std::string> ring_candidates(std::size_t i) {
  std::vector<std::string> out;
  for (const auto& k : schema())
    if (k.section == "rings") out.push_back("rings[" + std::to_string(i) + "]." + std::string(k.name));
  return out;
}

std::string unknown_key_message(std::string_view given, const std::vector<std::string>& candidates) {
  std::string msg = "unknown key '" + std::string(given) + "'";
  std::string s = closest(given, candidates);
  if (!s.empty()) return msg + " (did you mean '" + s + "'?)";
  // Nothing close: list the keys of the section if the section exists, otherwise the sections.
  std::string sec = head(given);
  if (sec.rfind("rings[", 0) == 0) sec = "rings";
  std::string list;
  if (is_section(sec)) {
    for (const auto& k : schema())
      if (k.section == sec) list += (list.empty() ? "" : ", ") + std::string(k.name);
    return msg + "; valid keys in [" + sec + "]: " + list;
  }
  std::set<std::string> seen;
  for (const auto& k : schema())
    if (seen.insert(std::string(k.section)).second) list += (list.empty() ? "" : ", ") + std::string(k.section);
  return msg + "; valid sections: " + list;
}


// A documented default that is itself a value ("0.01", "2*pi", "\"hpm\"") rather than a rule.
bool is_value_text(std::string_view text) {
  try {
    parse_pi_expression(text);
    return true;
  } catch (const std::invalid_argument&) {}
  try {
    const std::string doc = "v = " + std::string(text) + "\n";
    toml::table t = toml::parse(std::string_view(doc), std::string_view("default"));
    return !t.empty();
  } catch (const toml::parse_error&) { return false; }
}

}  // namespace config_internal

using namespace config_internal;

std::vector<KeyDoc> config_keys() {
  std::vector<KeyDoc> out;
  for (const auto& k : schema()) {
    std::string type;
    switch (k.type) {
      case Type::real: type = "real"; break;
      case Type::integer: type = "integer"; break;
      case Type::boolean: type = "boolean"; break;
      case Type::string: type = "string"; break;
      case Type::choice: type = "string"; break;
      case Type::real_pair: type = "[x, y]"; break;
      case Type::int_pair: type = "[i, j] integers"; break;
      case Type::real_list: type = "array of reals"; break;
      case Type::int_list: type = "array of integers"; break;
      case Type::pair_list: type = "array of [x, y]"; break;
    }
    out.push_back({k.dotted(), type, std::string(k.default_text), is_value_text(k.default_text), std::string(k.unit),
                   k.allowed_text(), std::string(k.doc)});
  }
  return out;
}

std::string config_keys_markdown() {
  std::ostringstream o;
  o << "# Case-file keys\n\n"
       "A case file is TOML. Sections and keys are listed below; any other key is an error (the closest\n"
       "valid key is suggested). `kelvin run CASE --set key=value` overrides a key before validation\n"
       "(value in TOML syntax; a bare word is taken as a string, e.g. `--set method.name=sph`;\n"
       "ring keys as `--set rings[0].M=800`, index = number of rings appends one).\n\n"
       "- Real numbers may be TOML numbers or strings with pi: an optional leading minus, then numbers and\n"
       "  `pi` joined by `*` and `/`, e.g. `\"2*pi\"`, `\"-pi\"`, `\"4*pi*pi\"`, `\"pi/2\"`. NaN and infinity are rejected.\n"
       "- Integers must be written without a decimal point.\n"
       "- Exactly one of `output.revolutions` and `output.times` is required; the times must increase and each\n"
       "  be a whole number of steps of `time.dt` (to 1e-9 relative).\n"
       "- Cross-field rules: `method.name = \"hpm\"` requires `domain.boundary = \"periodic\"`; `two_vortex` and\n"
       "  `gaussian_vortex` require `physics.f0 != 0` or `initial.balance_f0 != 0`, `output.revolutions` requires\n"
       "  `physics.f0 != 0`; periodic SPH needs the kernel\n"
       "  support (2 hs, Gaussian 3 hs, hs = h_factor L/n) below L/2; `wave` needs |amplitude| < H and a\n"
       "  non-zero mode; every initial state needs a depth h0 > 0 (and finite) at every particle (checked when the lattice is\n  built, before any step: the vortices fail it when `initial.q_amp` is too large for physics.H); the vortices and the wave need a periodic domain; each `rings[].sample_M` divides `rings[].M`; `controls.grid_gradient` (and its alias `grid_gradient_force`), `controls.tracers_follow_mean_velocity` and `controls.force_kernel_scale` are HPM only; `sph.viscosity_alpha`, `sph.viscosity_beta` and `sph.xsph_eps` SPH only (XSPH not with `time.integrator = \"rk4\"`); a grid-gradient force and a kernel scale other than 1 exclude each other.\n"
       "- Keys of the other initial conditions are accepted and ignored (so `--set initial.kind=...` works).\n"
       "- `[[rings]]` may repeat; without it the run has no tracer loops. Revolution = 4*pi/|f0|.\n"
       "- The `controls` keys are DELIBERATELY WRONG negative controls (docs/method.md section 7): never for a real result.\n\n";
  auto col = [](const char* name) { return text::Column{name, "", "", text::Align::none}; };
  text::Table t({col("Key"), col("Type"), col("Default"), col("Unit"), col("Allowed"), col("Description")});
  for (const auto& k : config_keys())
    t.add_row({text::Cell::code(k.name), text::Cell::text(k.type),
               k.default_is_value ? text::Cell::code(k.default_text) : text::Cell::text(k.default_text),
               text::Cell::text(k.unit), text::Cell::text(k.allowed), text::Cell::text(k.doc)});
  o << t.markdown();
  return o.str();
}

const std::vector<std::string>& integrator_names() { return k_integrators; }

}  // namespace kelvin
