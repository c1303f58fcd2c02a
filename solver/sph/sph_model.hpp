#pragma once
// Standard SPH for the rotating shallow-water equations, paper section 3 (METHOD 2):
//   depth   hbar(x) = sum_j m_j psi(x - X_j)                                    (eq. 3.2)
//   force   du_k/dt = -c0 grad hbar(X_k) = -c0 sum_j m_j grad psi(X_k - X_j)    (eq. 3.6)
//   energy  H = sum_k |p_k|^2 / (2 m_k) + (c0/2) sum_{l,k} m_k m_l psi(X_l - X_k) (eq. 3.7)
// with a radial kernel psi of smoothing length hs = h_factor * lattice spacing (kernels.hpp).
// The potential part of (3.7) is (c0/2) sum_k m_k hbar(X_k), self terms (psi(0)) included, and
// dH/dX_k = c0 m_k grad hbar(X_k): the force is exactly -grad H. Since psi is radial and
// separations are minimum images d = min_image(X_k - X_j), grad psi(d_kj) = -grad psi(d_jk)
// exactly in floating point, so pair forces are antisymmetric and linear momentum is conserved
// to round-off when f0 = 0 (and angular momentum in free space).
//
// Cost: O(N + n_points * n_neighbours) per update + evaluation with the cell list; memory O(N).
// Deterministic (fixed summation order), single-threaded, no allocation in gradient()/depth().
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "solver/config.hpp"
#include "solver/model.hpp"
#include "solver/sph/cell_list.hpp"
#include "solver/sph/kernels.hpp"

namespace kelvin {

class SphModel final : public Model {
 public:
  // hs = options.h_factor * lattice_spacing. Throws std::invalid_argument if hs is not positive
  // or, in a periodic box, if the kernel support is not below L/2.
  // force_brute_force: O(N^2) neighbour loop instead of the cell list (tests).
  SphModel(const Physics& physics, const SphOptions& options, double lattice_spacing,
           bool force_brute_force = false);

  std::string name() const override;  // "sph-<kernel>", e.g. "sph-wendland_c2"

  // Index the massive particles (positions may be unwrapped in a periodic box) and copy their
  // masses. Throws std::invalid_argument if massive.m does not match massive.x in size.
  void update(const Particles& massive) override;

  // grad hbar and hbar at points (periodic: folded with floor; non-finite points give NaN).
  // Throws std::invalid_argument if the spans differ in size.
  void gradient(std::span<const double> x, std::span<const double> y,
                std::span<double> gx, std::span<double> gy) const override;
  void depth(std::span<const double> x, std::span<const double> y,
             std::span<double> h) const override;

  // (c0/2) sum_k m_k hbar(X_k) over `massive` (the particles of the last update), eq. 3.7.
  double potential_energy(const Particles& massive) const override;

  double resolution_length() const override { return hs_; }

  double smoothing_length() const { return hs_; }
  double support_radius() const { return support_; }  // [length]
  SphKernelKind kernel() const { return options_.kernel; }
  const sph::CellList& cell_list() const { return cells_; }

 private:
  template <class K>
  double depth_at(double x, double y) const;
  template <class K>
  void gradient_at(double x, double y, double& gx, double& gy) const;

  Physics physics_;
  SphOptions options_;
  double hs_ = 0;
  double support_ = 0;
  bool force_brute_force_ = false;
  sph::CellList cells_;
  std::vector<double> m_;  // masses of the indexed particles, input order
};

}  // namespace kelvin
