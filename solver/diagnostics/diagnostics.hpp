#pragma once
// Global conservation diagnostics (docs/method.md section 5): mass, energy (eq. 3.7 / 5.3), linear momentum,
// angular momentum (free space), and the available energy used to make energy errors honest.
#include <array>

#include "solver/core/model.hpp"
#include "solver/core/particles.hpp"
#include "solver/core/physics.hpp"
#include "solver/diagnostics/pv.hpp"
#include "solver/sph/sph_model.hpp"

namespace kelvin {

struct Conserved {
  double mass = 0;
  double kinetic = 0;     // sum m |u|^2 / 2
  double potential = 0;   // the model's potential energy of the current field
  double energy = 0;      // kinetic + potential
  double px = 0, py = 0;  // sum m u
  double angular = 0;     // sum m ((X - c) x u + (f0/2) |X - c|^2), c the centre: the rotating frame's
                          // invariant (the f0 term is the frame's); NaN in a periodic box (not defined there)
};

// The model's field must be current for `massive`.
Conserved conserved_quantities(const Physics& phys, const Model& model, const Particles& massive);

// H_rest: the method's energy of the resting lattice, the particles at the given positions (the
// lattice at t = 0) each with the mean mass (sum m) / N and at rest, evaluated by `scratch` (a
// model of the run's configuration that the caller does not use otherwise: it is updated here).
// For HPM a uniform lattice with a whole number of particles per cell side spreads to the uniform
// depth (partition of unity of the B-splines), so H_rest = c0 (sum m)^2 / (2 L^2) to round-off;
// for SPH the lattice's own interaction energy (c0/2) sum_k m_k hbar(X_k) carries the kernel's
// lattice-sum error and the self terms (eq. 3.7), which are not available to the flow.
double resting_lattice_energy(Model& scratch, const Particles& lattice);

// H(0) - H_rest: the energy above that of the resting lattice (docs/method.md section 5).
// Errors relative to H itself look ~1000x smaller than they are; relative to
// H(0) - c0 (sum m)^2 / (2 L^2) an SPH run's look about 20x smaller than they are (the
// lattice's interaction energy is most of that difference). Zero for a resting start.
double available_energy(Model& scratch, const Particles& lattice, double energy);

// Linear momentum in the rotating frame. The Coriolis sub-flow turns every velocity clockwise by
// f0 tau (solver/time/integrators.cpp, Q = [[c, s], [-s, c]]), and the pressure forces sum to
// zero (exactly for SPH's antisymmetric pair forces, eq. 3.6; to the grid's breaking of the
// translation symmetry for HPM), so dP/dt = -f0 J P and P(t) = Q(f0 t) P(0): with P(0) != 0 the
// momentum rotates (inertial oscillation) and |P(t) - P(0)| is not a conservation error. The
// conserved combination is the momentum turned back by the frame, Q(f0 t)^-1 P(t) =
// (c px - s py, s px + c py), c = cos(f0 t), s = sin(f0 t); equal to P(t) when f0 = 0.
// (In free space it equals P + f0 J sum m X up to the constant f0 J sum m X(0).)
std::array<double, 2> momentum_unrotated(double px, double py, double f0, double t);

// Particle-noise energy E_noise = sum_k m_k |u_k - u-bar(X_k)|^2 / 2 (docs/method.md section 5):
// the kinetic energy of the particle velocities about the mass-weighted field u-bar of paper
// eq. 3.4, evaluated at the particles with `ubar` (MeanVelocity, pv.hpp: m_k and m_k u_k spread
// onto the method's own grid with the B-splines, u-bar = interpolated momentum / interpolated
// depth). In an ordered flow u_k is close to u-bar(X_k) (the difference is the smoothing of the
// field over a few grid cells); when the flow breaks down at the particle scale the particles'
// velocities scatter about their neighbours' mean and E_noise grows to a fraction of the kinetic
// energy. Cost O(N): one spread of three moments and one interpolation of three fields.
// Updates `ubar` from `massive`.
double particle_noise_energy(const Particles& massive, MeanVelocity& ubar);

// The same for SPH with its own u-bar (docs/method.md section 5): E_noise = sum_k m_k |u_k -
// u-bar(X_k)|^2 / 2 with u-bar(x) = sum_l m_l psi(x - X_l) u_l / hbar(x) of eq. 3.4 and the model's
// kernel psi (SphModel::mean_velocity), the self term l = k included. `model` must be current for
// `massive`. Zero for a uniform velocity (the weights are a partition of unity); for a smooth
// field it is the kernel's smoothing error, O(hs^2) in the velocity; disorder at the particle
// scale raises it towards a fraction of the kinetic energy.
double sph_particle_noise_energy(const Particles& massive, const SphModel& model);

}  // namespace kelvin
