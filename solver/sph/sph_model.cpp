// SPH depth, gradient and potential energy, paper section 3, eqs. 3.2, 3.6 and 3.7.
// The kernel is resolved once per call (visit_kernel); the pair loops are templated on it.
//
// Two evaluation paths besides the brute-force one (sph_model.hpp):
//  - at the particles of the last update() (the forces of every step, the potential energy):
//    a symmetric sweep over the cell list, every pair once (sweep());
//  - at any other points (tracers, diagnostics grids): a gather over the cell-list ranges of
//    each point (gather()).
// Both are the pair loops of sph_kernels.cpp, compiled once per SIMD target
// (solver/simd/dispatch.hpp) and called through simd::kernels().sph.
#include "solver/sph/sph_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "solver/simd/dispatch.hpp"
#include "solver/sph/sph_kernels.hpp"

namespace kelvin {

namespace {
using sph::CellList;
constexpr double nan_value = std::numeric_limits<double>::quiet_NaN();
}  // namespace

SphModel::SphModel(const Physics& physics, const SphOptions& options, double lattice_spacing, bool force_brute_force)
    : physics_(physics),
      options_(options),
      hs_(options.h_factor * lattice_spacing),
      support_(sph::kernel_support(options.kernel) * hs_),
      force_brute_force_(force_brute_force) {
  if (!(hs_ > 0.0) || !std::isfinite(hs_)) {
    std::ostringstream msg;
    msg << "SphModel: smoothing length hs = h_factor * lattice_spacing = " << options.h_factor << " * "
        << lattice_spacing << " must be positive and finite";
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
  raw_x_.clear();  // until the build succeeds, no query is taken for the indexed points
  raw_y_.clear();
  cells_.build(physics_, massive.x, massive.y, support_, force_brute_force_);
  const std::size_t n = massive.x.size();
  m_.assign(massive.m.begin(), massive.m.end());
  raw_x_.assign(massive.x.begin(), massive.x.end());
  raw_y_.assign(massive.y.begin(), massive.y.end());
  if (!cells_.uses_brute_force()) {
    ms_.resize(n + CellList::padding);
    const std::uint32_t* index = cells_.slot_index().data();
    const double* m = m_.data();
    for (std::size_t s = 0; s < n; ++s) ms_[s] = m[index[s]];
    std::fill(ms_.begin() + static_cast<std::ptrdiff_t>(n), ms_.end(), 0.0);
    acc_x_.resize(n + CellList::padding);
    acc_y_.resize(n + CellList::padding);
  }
}

bool SphModel::are_indexed_points(std::span<const double> x, std::span<const double> y) const {
  const std::size_t n = x.size();
  if (n != raw_x_.size() || y.size() != n || n == 0) return false;
  return std::memcmp(x.data(), raw_x_.data(), n * sizeof(double)) == 0 &&
         std::memcmp(y.data(), raw_y_.data(), n * sizeof(double)) == 0;
}

template <class K>
void SphModel::gradient_impl(std::span<const double> x, std::span<const double> y, std::span<double> gx,
                             std::span<double> gy) const {
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(x.size());
  const typename K::template Coeffs<double> cs(hs_);
  if (cells_.uses_brute_force()) {
    const double* m = m_.data();
    for (std::ptrdiff_t i = 0; i < n; ++i) {
      if (!std::isfinite(x[i]) || !std::isfinite(y[i])) {
        gx[i] = gy[i] = nan_value;
        continue;
      }
      double ax = 0.0, ay = 0.0;
      cells_.for_each_neighbour_brute_force(x[i], y[i], [&](std::size_t j, double dx, double dy, double r2) {
        const double f = m[j] * K::grad_r2(r2, cs);  // m_j F(r); grad psi = F d
        ax += f * dx;
        ay += f * dy;
      });
      gx[i] = ax;
      gy[i] = ay;
    }
    return;
  }
  const CellList& cl = cells_;
  const double* ms = ms_.data();
  if (are_indexed_points(x, y)) {
    double* ax = acc_x_.data();
    double* ay = acc_y_.data();
    std::fill(acc_x_.begin(), acc_x_.end(), 0.0);
    std::fill(acc_y_.begin(), acc_y_.end(), 0.0);
    simd::kernels().sph->sweep(K::kind, sph::Sweep::gradient, cl, ms, hs_, ax, ay);
    const std::uint32_t* index = cl.slot_index().data();
    for (std::ptrdiff_t s = 0; s < n; ++s) {  // acc holds -grad hbar
      gx[index[s]] = -ax[s];
      gy[index[s]] = -ay[s];
    }
    return;
  }
  simd::kernels().sph->gather(K::kind, true, cl, ms, hs_, x.data(), y.data(), x.size(), gx.data(), gy.data());
}

template <class K>
void SphModel::depth_impl(std::span<const double> x, std::span<const double> y, std::span<double> h) const {
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(x.size());
  const typename K::template Coeffs<double> cs(hs_);
  if (cells_.uses_brute_force()) {
    const double* m = m_.data();
    for (std::ptrdiff_t i = 0; i < n; ++i) {
      if (!std::isfinite(x[i]) || !std::isfinite(y[i])) {
        h[i] = nan_value;
        continue;
      }
      double a = 0.0;
      cells_.for_each_neighbour_brute_force(
          x[i], y[i], [&](std::size_t j, double, double, double r2) { a += m[j] * K::value_r2(r2, cs); });
      h[i] = a;
    }
    return;
  }
  const CellList& cl = cells_;
  const double* ms = ms_.data();
  if (are_indexed_points(x, y)) {
    double* ah = acc_x_.data();
    std::fill(acc_x_.begin(), acc_x_.end(), 0.0);
    simd::kernels().sph->sweep(K::kind, sph::Sweep::depth, cl, ms, hs_, ah, nullptr);
    const std::uint32_t* index = cl.slot_index().data();
    for (std::ptrdiff_t s = 0; s < n; ++s) h[index[s]] = ah[s];
    return;
  }
  simd::kernels().sph->gather(K::kind, false, cl, ms, hs_, x.data(), y.data(), x.size(), h.data(), nullptr);
}

void SphModel::gradient(std::span<const double> x, std::span<const double> y, std::span<double> gx,
                        std::span<double> gy) const {
  const std::size_t n = x.size();
  if (y.size() != n || gx.size() != n || gy.size() != n) {
    throw std::invalid_argument("SphModel::gradient: x, y, gx and gy must have equal size");
  }
  sph::visit_kernel(options_.kernel, [&](auto kernel) { gradient_impl<decltype(kernel)>(x, y, gx, gy); });
}

void SphModel::depth(std::span<const double> x, std::span<const double> y, std::span<double> h) const {
  const std::size_t n = x.size();
  if (y.size() != n || h.size() != n) {
    throw std::invalid_argument("SphModel::depth: x, y and h must have equal size");
  }
  sph::visit_kernel(options_.kernel, [&](auto kernel) { depth_impl<decltype(kernel)>(x, y, h); });
}

void SphModel::viscous_acceleration(double alpha, double beta, std::span<const double> mu, std::span<const double> mv,
                                    std::span<const double> mh, std::span<const double> x, std::span<const double> y,
                                    std::span<const double> u, std::span<const double> v, std::span<const double> h,
                                    std::span<double> ax, std::span<double> ay) const {
  const std::size_t n = x.size(), nm = m_.size();
  if (mu.size() != nm || mv.size() != nm || mh.size() != nm)
    throw std::invalid_argument(
        "SphModel::viscous_acceleration: massive velocities and depths must match the indexed particles");
  if (y.size() != n || u.size() != n || v.size() != n || h.size() != n || ax.size() != n || ay.size() != n)
    throw std::invalid_argument("SphModel::viscous_acceleration: x, y, u, v, h, ax and ay must have equal size");
  const double eta2 = 0.01 * hs_ * hs_, c0 = physics_.c0, hs = hs_;
  sph::visit_kernel(options_.kernel, [&](auto kernel) {
    using K = decltype(kernel);
    for (std::size_t i = 0; i < n; ++i) {
      double sx = 0.0, sy = 0.0;
      cells_.for_each_neighbour(x[i], y[i], [&](std::size_t j, double dx, double dy, double r2) {
        const double dot = (u[i] - mu[j]) * dx + (v[i] - mv[j]) * dy;
        if (!(dot < 0.0)) return;  // receding or the point itself
        const double m = hs * dot / (r2 + eta2);
        const double hij = 0.5 * (h[i] + mh[j]);
        const double pi = (-alpha * std::sqrt(c0 * hij) * m + beta * m * m) / hij;
        const double f = m_[j] * pi * K::grad_factor(std::sqrt(r2), hs);
        sx -= f * dx;
        sy -= f * dy;
      });
      ax[i] = sx;
      ay[i] = sy;
    }
  });
}

void SphModel::mean_velocity(std::span<const double> mu, std::span<const double> mv, std::span<const double> x,
                             std::span<const double> y, std::span<double> ubar, std::span<double> vbar) const {
  const std::size_t n = x.size(), nm = m_.size();
  if (mu.size() != nm || mv.size() != nm)
    throw std::invalid_argument("SphModel::mean_velocity: massive velocities must match the indexed particles");
  if (y.size() != n || ubar.size() != n || vbar.size() != n)
    throw std::invalid_argument("SphModel::mean_velocity: x, y, ubar and vbar must have equal size");
  num_x_.resize(n);
  num_y_.resize(n);
  scratch_.resize(n);
  if (cells_.uses_brute_force()) {
    sph::visit_kernel(options_.kernel, [&](auto kernel) {
      using K = decltype(kernel);
      const typename K::template Coeffs<double> cs(hs_);
      for (std::size_t i = 0; i < n; ++i) {
        double h = 0.0, hu = 0.0, hv = 0.0;
        cells_.for_each_neighbour_brute_force(x[i], y[i], [&](std::size_t j, double, double, double r2) {
          const double w = m_[j] * K::value_r2(r2, cs);
          h += w;
          hu += w * mu[j];
          hv += w * mv[j];
        });
        scratch_[i] = std::isfinite(x[i]) && std::isfinite(y[i]) ? h : nan_value;
        num_x_[i] = hu;
        num_y_[i] = hv;
      }
    });
  } else {
    const std::uint32_t* index = cells_.slot_index().data();
    mom_x_.assign(nm + CellList::padding, 0.0);
    mom_y_.assign(nm + CellList::padding, 0.0);
    for (std::size_t s = 0; s < nm; ++s) {
      mom_x_[s] = m_[index[s]] * mu[index[s]];
      mom_y_[s] = m_[index[s]] * mv[index[s]];
    }
    const auto& k = *simd::kernels().sph;
    k.gather(options_.kernel, false, cells_, ms_.data(), hs_, x.data(), y.data(), n, scratch_.data(), nullptr);
    k.gather(options_.kernel, false, cells_, mom_x_.data(), hs_, x.data(), y.data(), n, num_x_.data(), nullptr);
    k.gather(options_.kernel, false, cells_, mom_y_.data(), hs_, x.data(), y.data(), n, num_y_.data(), nullptr);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const double h = scratch_[i];
    ubar[i] = h > 0.0 ? num_x_[i] / h : nan_value;
    vbar[i] = h > 0.0 ? num_y_[i] / h : nan_value;
  }
}

double SphModel::potential_energy(const Particles& massive) const {
  const std::size_t n = massive.x.size();
  if (massive.y.size() != n || massive.m.size() != n) {
    throw std::invalid_argument("SphModel::potential_energy: massive particles need x, y and m of equal size");
  }
  double s = 0.0;
  if (!cells_.uses_brute_force() && are_indexed_points(massive.x, massive.y) && massive.m == m_) {
    // The pair sum of eq. 3.7 directly, each pair once (Sweep::energy), summed in slot order.
    const CellList& cl = cells_;
    const double* ms = ms_.data();
    double* e = acc_x_.data();
    simd::kernels().sph->sweep(options_.kernel, sph::Sweep::energy, cl, ms, hs_, e, nullptr);
    for (std::size_t i = 0; i < n; ++i) s += ms[i] * e[i];
  } else {
    // sum_k m_k hbar(X_k): depth at every point, then summed in input order.
    scratch_.resize(n);
    depth(massive.x, massive.y, scratch_);
    for (std::size_t k = 0; k < n; ++k) s += massive.m[k] * scratch_[k];
  }
  return 0.5 * physics_.c0 * s;
}

}  // namespace kelvin
