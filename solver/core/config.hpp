#pragma once
// The resolved configuration of one run: every value a case file can set, with its default.
// Reading, validation and documentation of the case-file keys live in config_io.{hpp,cpp};
// this header is plain data so that the solver does not depend on the file format.
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "solver/core/physics.hpp"

namespace kelvin {

enum class MethodKind { hpm, sph };
enum class SphKernelKind { wendland_c2, cubic_spline, gaussian, gaussian_c2 };
enum class InitialKind { two_vortex, gaussian_vortex, wave, taylor_green, rest };
enum class RingShape { circle, polyline };
// Initial velocity of the tracers (docs/method.md section 4): the circulation theorem of the
// paper's section 4 holds for ANY smooth initial velocity field u(X) of the loop evolved by
// eq. 4.1, so the tracers need not carry the model's own balanced velocity.
//   model:     u = (c0/f0) J grad hbar(X, 0) of the model's depth, as the massive particles
//   smooth:    u = (c0/f0) J grad h0(X) of the analytic initial depth (the vortex cases)
//   automatic: smooth for SPH (its depth hbar has a ripple at the particle scale, so the model's
//              field is rough between particles and the loop integral is not resolved by any
//              M), model for HPM (its hbar is smooth; the reference results are kept)
// The analytic cases (wave, Taylor-Green, rest) set the analytic field either way.
enum class TracerVelocity { automatic, model, smooth };
// Under XSPH (SphOptions::xsph_eps > 0, docs/method.md section 2.1), what the loop's tracers are:
//   momentum:     they move like particles, X' = (1 - eps) u + eps u-bar(X), u' = -c0 grad hbar - f0 J u,
//                 and C_M is the circulation of their own u (the momentum field)
//   drift:        they move the same way; C_M is the circulation of the drift velocity w = X'
//   interpolated: they follow eq. 4.1 unchanged (X' = u), the interpolated field of the paper's
//                 section 4, which no longer passes through the particles; C_M of u
enum class XsphLoop { momentum, drift, interpolated };

struct HpmOptions {
  int grid = 32;          // n x n grid nodes, dx = L / n
  double alpha_dx = 2.0;  // smoothing length alpha of S = (1 - alpha^2 Lap)^-1, in units of dx
  int sort_every = 50;    // steps between sorts of the massive particles by grid cell; 0: never
};

struct SphOptions {
  SphKernelKind kernel = SphKernelKind::wendland_c2;
  double h_factor = 1.3;  // smoothing length hs in units of the lattice spacing L / n
  // Monaghan's artificial viscosity (sph_model.hpp viscous_acceleration); 0 and 0: none (the
  // Hamiltonian SPH of paper section 3).
  double viscosity_alpha = 0.0;
  double viscosity_beta = 0.0;
  bool viscous() const { return viscosity_alpha != 0.0 || viscosity_beta != 0.0; }
  // XSPH (solver/sph/xsph.hpp, docs/method.md section 2.1): particles drift with
  // (1 - eps) u_k + eps u-bar(X_k); 0: plain SPH (the step is bitwise that without the option).
  double xsph_eps = 0.0;
  XsphLoop xsph_loop = XsphLoop::momentum;
};

struct InitialOptions {
  InitialKind kind = InitialKind::two_vortex;
  // PV vortices (docs/method.md section 6): q' = q_amp f0 sum_v G(x - c_v), G a periodised Gaussian of peak 1.
  double q_amp = 0.25;
  double sigma = 0.5;
  std::vector<std::array<double, 2>> centres = {{-0.8, 0.0}, {0.8, 0.0}};
  // Plane inertia-gravity wave: h = H + amplitude cos(k . x), k = 2 pi mode / L.
  double amplitude = 1e-4;
  std::array<int, 2> mode = {1, 0};
  // Taylor-Green: u = U0 sin(kx) cos(ky), v = -U0 cos(kx) sin(ky), k = 2 pi k_mode / L.
  double U0 = 1.0;
  int k_mode = 1;
  TracerVelocity tracer_velocity = TracerVelocity::automatic;
  // The Coriolis parameter of the vortices' QG inversion and geostrophic velocity; 0: physics.f0.
  // Set with physics.f0 = 0 it starts the vortex cases out of balance in a non-rotating run (the
  // circulation theorem needs no balance, docs/method.md section 4).
  double balance_f0 = 0.0;
  double balance_f0_or(double f0) const { return balance_f0 != 0.0 ? balance_f0 : f0; }
};

struct RingSpec {
  RingShape shape = RingShape::circle;
  std::array<double, 2> centre = {0.0, 0.0};
  double radius = 1.0;
  std::vector<std::array<double, 2>> points;  // polyline vertices (closed implicitly)
  std::size_t M = 3200;                       // tracers on the ring
  std::vector<std::size_t> sample_M;          // resolutions reported; default {M}
  // Where the M tracers sit in the initial loop parameter s (docs/method.md section 5.2):
  // uniform s_m = 2 pi m / M, or adapted s_m = phi(2 pi m / M) with phi the inverse of the map
  // of the density rho(s) = density[0] + sum_k density[2k-1] cos ks + density[2k] sin ks
  // (solver/loops/adapted.hpp).
  bool adapted = false;
  std::vector<double> density;  // [a0, a1, b1, ..., aK, bK]; used when adapted
};

// A patch of zero-mass tracers on a square lattice in label space (docs/method.md section 4,
// paper eqs. 4.1-4.4): nodes a_ij = origin + (i, j) size / cells, i, j = 0..cells, placed at
// X(a, 0) = a and moved like every tracer. Sub-sampling every cells / c-th node gives the same
// patch at c cells per side, so one simulation yields every label resolution delta a = size / c.
struct PatchSpec {
  std::array<double, 2> origin = {-0.5, -0.5};  // lower-left label corner
  double size = 1.0;                            // side of the label square
  std::size_t cells = 0;                        // cells per side of the finest lattice; 0: no patch
  std::vector<std::size_t> sample_cells;        // resolutions reported; each divides cells; default {cells}
};

// HPM force variants of the grid-gradient control (docs/method.md section 7 item 1): the field under the
// B-spline interpolation is a grid gradient of the smoothed depth g instead of g itself.
enum class GridGradient {
  off,       // the analytic gradient of the interpolant (correct)
  centred,   // centred differences of g on the grid
  spectral,  // the exact spectral gradient of g on the grid, i k g_hat (Nyquist modes dropped)
};

// docs/method.md section 7: deliberately wrong variants. Off by default; used by the controls
// study and the gate to prove that breakage is caught. Never turn these on for a real result.
struct Controls {
  GridGradient grid_gradient = GridGradient::off;  // item 1, HPM: force from a grid gradient
  bool explicit_coriolis = false;                  // item 2: Coriolis applied explicitly inside the kick
  bool circulation_without_rotation = false;       // item 3: C_M from u alone (drops (f0/2) J X)
  bool wrap_tracers = false;                       // item 4: tracer positions folded into the box
  bool tracers_follow_mean_velocity = false;       // item 5, HPM: tracers move with u-bar (eq. 3.4), not eq. 4.1
  double force_kernel_scale = 1.0;                 // item 6, HPM: force from a B-spline of width scale dx
  bool any() const {
    return grid_gradient != GridGradient::off || explicit_coriolis || circulation_without_rotation || wrap_tracers ||
           tracers_follow_mean_velocity || force_kernel_scale != 1.0;
  }
};

struct RunConfig {
  Physics physics;
  int n_side = 128;  // particles on an n_side x n_side cell-centred lattice
  MethodKind method = MethodKind::hpm;
  HpmOptions hpm;
  SphOptions sph;
  InitialOptions initial;
  std::vector<RingSpec> rings;
  PatchSpec patch;
  std::string integrator = "strang";
  double dt = 0.01;                  // [time]
  bool allow_unstable = false;       // run even above the linear stability bound (stability.hpp)
  std::vector<double> output_times;  // [time], increasing, each a whole number of steps
  int diagnostics_every = 1;         // steps between rows of diagnostics.csv
  long checkpoint_every = 0;         // steps between checkpoints of `kelvin run` (0: none; io/checkpoint.hpp)
  bool pv = true;                    // PV diagnostics at t = 0 and the output times
  int pv_grid = 0;                   // their grid, nodes per side; 0: hpm.grid
  int pv_grid_resolved() const { return pv_grid > 0 ? pv_grid : hpm.grid; }
  std::vector<double> snapshot_times;  // [time], each one of output_times
  int snapshot_grid = 128;             // plotting grid of the snapshots, nodes per side
  Controls controls;
  std::string name = "case";  // label for tables
};

}  // namespace kelvin
