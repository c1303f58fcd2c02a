// XSPH drift velocity (xsph.hpp; docs/method.md section 2.1).
#include "solver/sph/xsph.hpp"

#include <stdexcept>
#include <string>

namespace kelvin {

XsphDrift::XsphDrift(const Physics& physics, const SphOptions& options, double lattice_spacing, double eps)
    : model_(physics, options, lattice_spacing), eps_(eps) {
  if (!(eps >= 0.0 && eps <= 1.0))
    throw std::invalid_argument("XsphDrift: eps = " + std::to_string(eps) + " must lie in [0, 1]");
}

void XsphDrift::update(const Particles& massive) {
  model_.update(massive);
  mu_.assign(massive.u.begin(), massive.u.end());
  mv_.assign(massive.v.begin(), massive.v.end());
}

void XsphDrift::evaluate(std::span<const double> x, std::span<const double> y, std::span<const double> u,
                         std::span<const double> v, std::span<double> wx, std::span<double> wy) {
  if (u.size() != x.size() || v.size() != x.size())
    throw std::invalid_argument("XsphDrift::evaluate: x, y, u, v, wx and wy must have equal size");
  model_.mean_velocity(mu_, mv_, x, y, wx, wy);  // u-bar into w, then the blend
  const double a = 1.0 - eps_;
  for (std::size_t k = 0; k < x.size(); ++k) {
    wx[k] = a * u[k] + eps_ * wx[k];
    wy[k] = a * v[k] + eps_ * wy[k];
  }
}

}  // namespace kelvin
