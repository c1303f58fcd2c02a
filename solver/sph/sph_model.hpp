#pragma once
// Standard SPH for the rotating shallow-water equations, paper section 3 (docs/method.md section 2):
//   depth   hbar(x) = sum_j m_j psi(x - X_j)                                    (eq. 3.2)
//   force   du_k/dt = -c0 grad hbar(X_k) = -c0 sum_j m_j grad psi(X_k - X_j)    (eq. 3.6)
//   energy  H = sum_k |p_k|^2 / (2 m_k) + (c0/2) sum_{l,k} m_k m_l psi(X_l - X_k) (eq. 3.7)
// with a radial kernel psi of smoothing length hs = h_factor * lattice spacing (kernels.hpp).
// The potential part of (3.7) is (c0/2) sum_k m_k hbar(X_k), self terms (psi(0)) included, and
// dH/dX_k = c0 m_k grad hbar(X_k): the force is exactly -grad H. psi is radial and every pair
// term is antisymmetric in floating point (below), so linear momentum is conserved to round-off
// when f0 = 0 (and angular momentum in free space).
//
// Cost: O(N + n_points * n_neighbours) per update + evaluation with the cell list; memory O(N).
// Three evaluation paths (sph_model.cpp):
//   - At the particles of the last update() (recognised by comparing the query positions with
//     the indexed ones bitwise; the forces of every step and the potential energy): a symmetric
//     sweep over the cell list that evaluates every pair within the support once, t = F(r) d,
//     and gives m_j t to one particle and -m_i t to the other (the pair forces are exactly
//     antisymmetric; for the energy, the pair sum of eq. 3.7 directly).
//   - At any other points (tracers, grids): a gather over the cell-list slot ranges of each
//     point, with d = (x - X_j) - s, bitwise Physics::min_image(x - X_j) for every pair within
//     the support (cell_list.hpp).
//   - force_brute_force, or too few cells: the O(N^2) loop over Physics::min_image separations.
// The cell-list loops take two candidate pairs per step (simd::vec, kernels.hpp) with the
// kernel inlined and no branch on data (pairs beyond the support or past a range end are masked
// by a select). Summation order is fixed by the input (cell order, lane = slot offset in its
// range modulo 2, lanes combined at the end), so results are deterministic; the paths differ
// from each other and from brute force by round-off only (tests: 1e-13 of the largest value).
// With OpenMP the loops are split among threads so that each output is still computed in the
// same order (the sweep by phases of row stripes, cell_list and sph_model.cpp): results are
// bitwise independent of the thread count. No allocation in gradient()/depth()/update() once
// the buffers have grown.
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "solver/core/config.hpp"
#include "solver/core/model.hpp"
#include "solver/sph/cell_list.hpp"
#include "solver/sph/kernels.hpp"

namespace kelvin {

class SphModel final : public Model {
 public:
  // hs = options.h_factor * lattice_spacing. Throws std::invalid_argument if hs is not positive
  // or, in a periodic box, if the kernel support is not below L/2.
  // force_brute_force: O(N^2) neighbour loop instead of the cell list (tests).
  SphModel(const Physics& physics, const SphOptions& options, double lattice_spacing, bool force_brute_force = false);

  std::string name() const override;  // "sph-<kernel>", e.g. "sph-wendland_c2"

  // Index the massive particles (positions may be unwrapped in a periodic box) and copy their
  // masses. Throws std::invalid_argument if massive.m does not match massive.x in size.
  void update(const Particles& massive) override;

  // grad hbar and hbar at points (periodic: folded with floor; non-finite points give NaN).
  // Throws std::invalid_argument if the spans differ in size.
  void gradient(std::span<const double> x, std::span<const double> y, std::span<double> gx,
                std::span<double> gy) const override;
  void depth(std::span<const double> x, std::span<const double> y, std::span<double> h) const override;

  // (c0/2) sum_k m_k hbar(X_k) over `massive` (the particles of the last update), eq. 3.7.
  // Uses an internal buffer: not to be called concurrently on one model.
  double potential_energy(const Particles& massive) const override;

  double resolution_length() const override { return hs_; }

  // Monaghan's artificial viscosity (Monaghan 1992, Annu. Rev. Astron. Astrophys. 30, eq. 4.1 with
  // the depth h as the density; paper section 5 mentions it, docs/method.md section 2):
  //   a_i = -sum_j m_j Pi_ij grad W(x_i - X_j),
  //   Pi_ij = (-alpha c_ij mu_ij + beta mu_ij^2) / h_ij  if u_ij . x_ij < 0 (approaching), else 0,
  //   mu_ij = hs u_ij . x_ij / (r_ij^2 + 0.01 hs^2), u_ij = u_i - U_j, x_ij = x_i - X_j (min image),
  //   h_ij = (h_i + H_j) / 2, c_ij = sqrt(c0 h_ij),
  // at the points (x, y) with velocities (u, v) and depths h, against the indexed massive particles
  // (velocities mu, mv and depths mh, in the order of the last update()). Pi_ij = Pi_ji, so for the
  // massive particles the pair terms are antisymmetric (momentum kept) and the kinetic energy
  // falls: sum_i m_i u_i . a_i = (1/2) sum_ij m_i m_j Pi_ij u_ij . grad W_ij <= 0 (grad W_ij is
  // F(r) x_ij with F < 0, and Pi_ij > 0 only where u_ij . x_ij < 0). A tracer is a point of zero
  // mass with its own velocity: it feels the same sum and gives nothing back. Plain per-point loop
  // over CellList::for_each_neighbour (reference code: no SIMD). Throws std::invalid_argument if
  // the spans differ in size.
  void viscous_acceleration(double alpha, double beta, std::span<const double> mu, std::span<const double> mv,
                            std::span<const double> mh, std::span<const double> x, std::span<const double> y,
                            std::span<const double> u, std::span<const double> v, std::span<const double> h,
                            std::span<double> ax, std::span<double> ay) const;

  // The mass-weighted velocity u-bar of paper eq. 3.4 at n points (docs/method.md section 2.1):
  //   u-bar(x) = sum_l m_l psi(x - X_l) u_l / hbar(x),
  // (mu, mv) the velocities of the indexed massive particles in the order of the last update().
  // The weights m_l psi(x - X_l) / hbar(x) are the partition of unity rho_l of eq. 3.3, so a
  // uniform velocity is reproduced to round-off. The numerator is the depth sum with the masses
  // m_l replaced by m_l u_l (the same gather, sph_kernels.hpp); the self term (x = X_l) included.
  // NaN where hbar(x) is not > 0 or a coordinate is not finite. Throws std::invalid_argument if the
  // spans differ in size. Uses internal buffers: not to be called concurrently on one model.
  void mean_velocity(std::span<const double> mu, std::span<const double> mv, std::span<const double> x,
                     std::span<const double> y, std::span<double> ubar, std::span<double> vbar) const;

  double smoothing_length() const { return hs_; }
  double support_radius() const { return support_; }  // [length]
  SphKernelKind kernel() const { return options_.kernel; }
  const sph::CellList& cell_list() const { return cells_; }

 private:
  // The points (x, y) are bitwise the positions given to the last update().
  bool are_indexed_points(std::span<const double> x, std::span<const double> y) const;
  template <class K>
  void gradient_impl(std::span<const double> x, std::span<const double> y, std::span<double> gx,
                     std::span<double> gy) const;
  template <class K> void depth_impl(std::span<const double> x, std::span<const double> y, std::span<double> h) const;

  Physics physics_;
  SphOptions options_;
  double hs_ = 0;
  double support_ = 0;
  bool force_brute_force_ = false;
  sph::CellList cells_;
  std::vector<double> m_;              // masses of the indexed particles, input order
  std::vector<double> ms_;             // the same in slot order, padded with zeros
  std::vector<double> raw_x_, raw_y_;  // positions given to update(), as given
  // Scratch of the const evaluations (sized in update(); no allocation in gradient()/depth()):
  // symmetric-sweep accumulators in slot order, and potential_energy()'s depths when it is not
  // given the indexed particles. A model is therefore not to be evaluated from two threads at
  // once (its loops use OpenMP themselves).
  mutable std::vector<double> acc_x_, acc_y_;
  mutable std::vector<double> scratch_;
  mutable std::vector<double> mom_x_, mom_y_, num_x_, num_y_;  // mean_velocity(): m u in slot order, the sums
};

}  // namespace kelvin
