#include "solver/diagnostics/diagnostics.hpp"

#include <cmath>
#include <vector>

namespace kelvin {

Conserved conserved_quantities(const Physics& phys, const Model& model, const Particles& p) {
  Conserved c;
  const double xc = phys.x0 + 0.5 * phys.L, yc = phys.y0 + 0.5 * phys.L;
  double ang = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const double m = p.m[k];
    c.mass += m;
    c.kinetic += 0.5 * m * (p.u[k] * p.u[k] + p.v[k] * p.v[k]);
    c.px += m * p.u[k];
    c.py += m * p.v[k];
    const double dx = p.x[k] - xc, dy = p.y[k] - yc;
    // In the rotating frame the invariant is the absolute angular momentum (Noether for the
    // rotation symmetry of eqs. 2.1-2.2): sum m (X x u + (f0/2) |X|^2) about the centre.
    ang += m * (dx * p.v[k] - dy * p.u[k] + 0.5 * phys.f0 * (dx * dx + dy * dy));
  }
  c.angular = phys.periodic ? NAN : ang;
  c.potential = model.potential_energy(p);
  c.energy = c.kinetic + c.potential;
  return c;
}

double resting_lattice_energy(Model& scratch, const Particles& lattice) {
  Particles rest = lattice.in_lattice_order();
  double mass = 0;
  for (double m : rest.m) mass += m;
  const double mean = rest.size() ? mass / static_cast<double>(rest.size()) : 0.0;
  for (std::size_t k = 0; k < rest.size(); ++k) {
    rest.m[k] = mean;
    rest.u[k] = rest.v[k] = 0;
  }
  scratch.update(rest);
  return scratch.potential_energy(rest);
}

double available_energy(Model& scratch, const Particles& lattice, double energy) {
  return energy - resting_lattice_energy(scratch, lattice);
}

std::array<double, 2> momentum_unrotated(double px, double py, double f0, double t) {
  if (f0 == 0) return {px, py};
  const double c = std::cos(f0 * t), s = std::sin(f0 * t);
  return {c * px - s * py, s * px + c * py};
}

namespace {
// sum_k m_k |u_k - ubar_k|^2 / 2
double noise_about(const Particles& p, const std::vector<double>& ub, const std::vector<double>& vb) {
  double e = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const double du = p.u[k] - ub[k], dv = p.v[k] - vb[k];
    e += 0.5 * p.m[k] * (du * du + dv * dv);
  }
  return e;
}
}  // namespace

double particle_noise_energy(const Particles& p, MeanVelocity& ubar) {
  ubar.update(p);
  std::vector<double> ub(p.size()), vb(p.size());
  ubar.evaluate(p.x, p.y, ub, vb);
  return noise_about(p, ub, vb);
}

double sph_particle_noise_energy(const Particles& p, const SphModel& model) {
  std::vector<double> ub(p.size()), vb(p.size());
  model.mean_velocity(p.u, p.v, p.x, p.y, ub, vb);
  return noise_about(p, ub, vb);
}

}  // namespace kelvin
