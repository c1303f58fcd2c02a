#pragma once
// Plain scalar reference loops of HPM (paper section 5, eq. 5.1; docs/method.md section 2), one
// point at a time as the paper states them, for the benchmarks' ratios (bench_hpm.cpp): what
// the fast kernels of spline_spread.cpp / spline_gather.cpp and the fused Strang step of
// integrators.cpp are measured against in the same run.
//   spread:      h_ij = scale sum_k m_k B(sx_k - i) B(sy_k - j)        on the n^2 grid, indices
//                folded periodically node by node (no halo)
//   interpolate: hbar(X_k) = sum_ij g_ij B(sx_k - i) B(sy_k - j)
//   gradient:    grad hbar(X_k) = dx^-1 sum_ij g_ij (B'(sx - i) B(sy - j), B(sx - i) B'(sy - j))
//   rotate:      METHOD 3's exact flow of the rotation sub-step (the kick before it and the fold
//                into the box after it), one particle at a time
// with s = (x - x0) / dx, B the cubic B-spline (solver/bspline.hpp, CubicBSpline::weights).
// PlainStrang is K(dt/2) R(dt) K(dt/2) (docs/method.md section 3) over these loops and HPM's FFT
// smoothing (HpmModel::smooth): the same map as the real "strang" step, without its fusions and
// without sorting. Nothing here is used by the solver.
#include <span>
#include <vector>

#include "solver/hpm/hpm_model.hpp"
#include "solver/particles.hpp"
#include "solver/physics.hpp"

namespace kelvin::bench {

struct PlainGrid {
  int n;
  double dx, inv_dx, x0, y0;
  PlainGrid(int n_, const Physics& ph) : n(n_), dx(ph.L / n_), inv_dx(n_ / ph.L), x0(ph.x0), y0(ph.y0) {}
};

void plain_spread(const PlainGrid& g, std::span<const double> x, std::span<const double> y,
                  std::span<const double> m, double scale, std::span<double> h);
void plain_interpolate(const PlainGrid& g, std::span<const double> field, std::span<const double> x,
                       std::span<const double> y, std::span<double> out);
void plain_gradient(const PlainGrid& g, std::span<const double> field, std::span<const double> x,
                    std::span<const double> y, std::span<double> gx, std::span<double> gy);
// u -= a g (when gx is given), then the exact rotation-drift over tau with Coriolis f0, then
// the fold into the periodic box.
void plain_rotate(Particles& p, const double* gx, const double* gy, double a, double tau, double f0,
                  const Physics& ph);

// The plain Strang step over the loops above (see the top of this file).
class PlainStrang {
 public:
  PlainStrang(const Physics& ph, const HpmOptions& opt);
  void step(Particles& p, double dt);

 private:
  void gradients(const Particles& p);  // spread, smooth, gradient at the particles

  Physics ph_;
  PlainGrid grid_;
  HpmModel smoother_;  // only its smooth() (set_grid_depth, smooth, smoothed_depth)
  std::vector<double> h_, gx_, gy_;
  bool current_ = false;
};

}  // namespace kelvin::bench
