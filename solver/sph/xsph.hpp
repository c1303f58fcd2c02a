#pragma once
// XSPH (paper section 3 and its footnote 1; Monaghan 1989, J. Comput. Phys. 82, eq. 2.6;
// docs/method.md section 2.1): the particles are advected with a blend of their own velocity and
// the mass-weighted velocity u-bar of eq. 3.4,
//   dX_k/dt = (1 - eps) u_k + eps u-bar(X_k),   u-bar(x) = sum_l m_l psi(x - X_l) u_l / hbar(x),
// while du_k/dt = -c0 grad hbar(X_k) - f0 J u_k is unchanged. eps = 1 is the paper's statement
// ("advecting the particles in the velocity field (3.4)", Monaghan's generic kernel taken to be
// psi); Monaghan's form u_k + eps sum_l m_l / rho_kl (u_l - u_k) W_kl is this one with rho_kl the
// depth hbar(X_k) at the particle (sum_l m_l W_kl / hbar(X_k) = 1); his symmetric rho_kl =
// (hbar_k + hbar_l) / 2 differs from it at the kernel's own smoothing error. eps = 0 is plain SPH.
// The flow is no longer Hamiltonian for eps > 0 (the drift is not dH/dp): energy (3.7) and
// circulation are no longer invariants.
#include <span>
#include <vector>

#include "solver/core/config.hpp"
#include "solver/core/particles.hpp"
#include "solver/sph/sph_model.hpp"
#include "solver/time/integrators.hpp"

namespace kelvin {

class XsphDrift final : public DriftVelocity {
 public:
  // Its own SphModel of the run's options (the drift is evaluated at the midpoint state of a
  // step, not at the positions of the force field). Throws std::invalid_argument as SphModel,
  // and if eps is not in [0, 1].
  XsphDrift(const Physics& physics, const SphOptions& options, double lattice_spacing, double eps);

  // Index the massive particles' positions and keep their velocities.
  void update(const Particles& massive) override;
  // w = (1 - eps) u + eps u-bar(x) at the points (x, y) with their own velocities (u, v).
  void evaluate(std::span<const double> x, std::span<const double> y, std::span<const double> u,
                std::span<const double> v, std::span<double> wx, std::span<double> wy) override;

  const SphModel& model() const { return model_; }

 private:
  SphModel model_;
  double eps_;
  std::vector<double> mu_, mv_;  // the massive velocities of the last update()
};

}  // namespace kelvin
