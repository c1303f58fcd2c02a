// SPH depth, gradient and potential energy, paper section 3, eqs. 3.2, 3.6 and 3.7.
// The kernel is resolved once per call (visit_kernel); the pair loops are templated on it.
#include "solver/sph/sph_model.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace kelvin {

SphModel::SphModel(const Physics& physics, const SphOptions& options, double lattice_spacing,
                   bool force_brute_force)
    : physics_(physics),
      options_(options),
      hs_(options.h_factor * lattice_spacing),
      support_(sph::kernel_support(options.kernel) * hs_),
      force_brute_force_(force_brute_force) {
  if (!(hs_ > 0.0) || !std::isfinite(hs_)) {
    std::ostringstream msg;
    msg << "SphModel: smoothing length hs = h_factor * lattice_spacing = " << options.h_factor
        << " * " << lattice_spacing << " must be positive and finite";
    throw std::invalid_argument(msg.str());
  }
  if (physics.periodic && !(support_ < 0.5 * physics.L)) {
    std::ostringstream msg;
    msg << "SphModel: kernel " << sph::kernel_name(options.kernel) << " has support "
        << sph::kernel_support(options.kernel) << " hs = " << support_
        << ", which must be less than L/2 = " << 0.5 * physics.L
        << " in a periodic box (minimum images); reduce h_factor or increase n_side";
    throw std::invalid_argument(msg.str());
  }
}

std::string SphModel::name() const { return "sph-" + std::string(sph::kernel_name(options_.kernel)); }

void SphModel::update(const Particles& massive) {
  if (massive.m.size() != massive.x.size() || massive.y.size() != massive.x.size()) {
    throw std::invalid_argument("SphModel::update: massive particles need x, y and m of equal size");
  }
  cells_.build(physics_, massive.x, massive.y, support_, force_brute_force_);
  m_.assign(massive.m.begin(), massive.m.end());
}

template <class K>
double SphModel::depth_at(double x, double y) const {
  if (!std::isfinite(x) || !std::isfinite(y)) return std::numeric_limits<double>::quiet_NaN();
  const double hs = hs_;
  const double* m = m_.data();
  double h = 0.0;
  cells_.for_each_neighbour(x, y, [&](std::size_t j, double, double, double r2) {
    h += m[j] * K::value(std::sqrt(r2), hs);
  });
  return h;
}

template <class K>
void SphModel::gradient_at(double x, double y, double& gx, double& gy) const {
  if (!std::isfinite(x) || !std::isfinite(y)) {
    gx = gy = std::numeric_limits<double>::quiet_NaN();
    return;
  }
  const double hs = hs_;
  const double* m = m_.data();
  double ax = 0.0, ay = 0.0;
  cells_.for_each_neighbour(x, y, [&](std::size_t j, double dx, double dy, double r2) {
    const double f = m[j] * K::grad_factor(std::sqrt(r2), hs);  // m_j F(r); grad psi = F d
    ax += f * dx;
    ay += f * dy;
  });
  gx = ax;
  gy = ay;
}

void SphModel::gradient(std::span<const double> x, std::span<const double> y,
                        std::span<double> gx, std::span<double> gy) const {
  const std::size_t n = x.size();
  if (y.size() != n || gx.size() != n || gy.size() != n) {
    throw std::invalid_argument("SphModel::gradient: x, y, gx and gy must have equal size");
  }
  sph::visit_kernel(options_.kernel, [&](auto kernel) {
    using K = decltype(kernel);
    for (std::size_t i = 0; i < n; ++i) gradient_at<K>(x[i], y[i], gx[i], gy[i]);
  });
}

void SphModel::depth(std::span<const double> x, std::span<const double> y,
                     std::span<double> h) const {
  const std::size_t n = x.size();
  if (y.size() != n || h.size() != n) {
    throw std::invalid_argument("SphModel::depth: x, y and h must have equal size");
  }
  sph::visit_kernel(options_.kernel, [&](auto kernel) {
    using K = decltype(kernel);
    for (std::size_t i = 0; i < n; ++i) h[i] = depth_at<K>(x[i], y[i]);
  });
}

double SphModel::potential_energy(const Particles& massive) const {
  const std::size_t n = massive.x.size();
  if (massive.y.size() != n || massive.m.size() != n) {
    throw std::invalid_argument(
        "SphModel::potential_energy: massive particles need x, y and m of equal size");
  }
  const double sum = sph::visit_kernel(options_.kernel, [&](auto kernel) {
    using K = decltype(kernel);
    double s = 0.0;
    for (std::size_t k = 0; k < n; ++k) s += massive.m[k] * depth_at<K>(massive.x[k], massive.y[k]);
    return s;
  });
  return 0.5 * physics_.c0 * sum;
}

}  // namespace kelvin
