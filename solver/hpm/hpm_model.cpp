// HPM field evaluation: spread -> smooth -> interpolate / analytic gradient (paper section 5,
// METHOD 2). See hpm_model.hpp for the equations.
#include "solver/hpm/hpm_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>


namespace kelvin {

namespace {
inline int fold(int i, int n) { return i < 0 ? i + n : (i >= n ? i - n : i); }
}  // namespace

HpmModel::HpmModel(const Physics& phys, const HpmOptions& opt, bool grid_gradient_force)
    : phys_(phys),
      n_(opt.grid),
      dx_(phys.L / opt.grid),
      alpha_(opt.alpha_dx * phys.L / opt.grid),
      grid_gradient_force_(grid_gradient_force),
      grid_(std::max(opt.grid, 4), phys.L, phys.x0, phys.y0),
      h_(static_cast<std::size_t>(n_) * n_, 0.0),
      g_(static_cast<std::size_t>(n_) * n_, 0.0),
      gp_(grid_.padded_size(), 0.0),
      fft_(n_) {
  if (!phys.periodic) throw std::invalid_argument("HPM needs a periodic domain");
  if (n_ < 4) throw std::invalid_argument("HPM grid must have at least 4 nodes per side");
  const int nc = fft_.n_complex();
  symbol_.resize(static_cast<std::size_t>(n_) * nc);
  const double norm = 1.0 / (static_cast<double>(n_) * n_);
  for (int i = 0; i < n_; ++i)
    for (int j = 0; j < nc; ++j) {
      const int mx = i <= n_ / 2 ? i : i - n_;
      symbol_[static_cast<std::size_t>(i) * nc + j] = smoothing_symbol(mx, j) * norm;
    }
  if (grid_gradient_force_) {
    gdx_.assign(g_.size(), 0.0);
    gdy_.assign(g_.size(), 0.0);
    gdxp_.assign(gp_.size(), 0.0);
    gdyp_.assign(gp_.size(), 0.0);
  }
}

double HpmModel::smoothing_symbol(int mx, int my) const {
  const double kk = 2 * std::numbers::pi / phys_.L;
  const double k2 = kk * kk * (static_cast<double>(mx) * mx + static_cast<double>(my) * my);
  return 1.0 / (1.0 + alpha_ * alpha_ * k2);
}

// Step 1: h_ij = dx^-2 sum_k m_k psi_ij(X_k) (spline_spread.cpp, chunked over threads).
void HpmModel::spread(const Particles& p) { grid_.spread(p.x, p.y, p.m, 1.0 / (dx_ * dx_), h_); }

// Step 2: g = S h in Fourier space; the symbol carries the 1/n^2 of the FFT round trip.
void HpmModel::smooth() {
  std::copy(h_.begin(), h_.end(), fft_.real());
  fft_.forward();
  std::complex<double>* spec = fft_.spectrum();
  const std::size_t ns = symbol_.size();
  for (std::size_t q = 0; q < ns; ++q) spec[q] *= symbol_[q];
  fft_.backward();
  std::copy(fft_.real(), fft_.real() + g_.size(), g_.begin());
  grid_.fill_padded(g_, gp_);
  if (grid_gradient_force_) {
    // Negative control: centred differences on the grid (not the gradient of the interpolant).
    const double inv2dx = 0.5 / dx_;
    for (int i = 0; i < n_; ++i)
      for (int j = 0; j < n_; ++j) {
        const std::size_t q = static_cast<std::size_t>(i) * n_ + j;
        gdx_[q] = (g_[static_cast<std::size_t>(fold(i + 1, n_)) * n_ + j] -
                   g_[static_cast<std::size_t>(fold(i - 1, n_)) * n_ + j]) * inv2dx;
        gdy_[q] = (g_[static_cast<std::size_t>(i) * n_ + fold(j + 1, n_)] -
                   g_[static_cast<std::size_t>(i) * n_ + fold(j - 1, n_)]) * inv2dx;
      }
    grid_.fill_padded(gdx_, gdxp_);
    grid_.fill_padded(gdy_, gdyp_);
  }
}

void HpmModel::set_grid_depth(std::span<const double> h) {
  if (h.size() != h_.size()) throw std::invalid_argument("set_grid_depth: size is not n*n");
  std::copy(h.begin(), h.end(), h_.begin());
}

void HpmModel::update(const Particles& massive) {
  spread(massive);
  smooth();
}

// The sub-flow rides along the spread (SplineGrid::spread with a move): one pass over the
// particles. The grid-gradient control has the same spread, so it fuses too.
bool HpmModel::update_moving(Particles& massive, const MoveRange& move) {
  grid_.spread(massive.x, massive.y, massive.m, 1.0 / (dx_ * dx_), h_, &move);
  smooth();
  return true;
}

// Step 4: grad hbar(x) = dx^-1 sum_ij g_ij (B'(sx - i) B(sy - j), B(sx - i) B'(sy - j)).
void HpmModel::gradient(std::span<const double> x, std::span<const double> y,
                        std::span<double> gx, std::span<double> gy) const {
  if (!grid_gradient_force_) {
    grid_.gradient(gp_.data(), x, y, gx, gy);
  } else {
    // Negative control: interpolate the centred grid differences with psi.
    grid_.interpolate2(gdxp_.data(), gdyp_.data(), x, y, gx, gy);
  }
}

// Step 4 with the kick in the same sweep (the grid-gradient control keeps the two loops).
bool HpmModel::gradient_kick(std::span<const double> x, std::span<const double> y,
                             std::span<double> gx, std::span<double> gy, std::span<double> u,
                             std::span<double> v, double a, const MoveRange* move) const {
  if (grid_gradient_force_) return false;
  grid_.gradient(gp_.data(), x, y, gx, gy, GridKick{u.data(), v.data(), a}, move);
  return true;
}

// Step 3: hbar(x) = sum_ij g_ij psi_ij(x).
void HpmModel::depth(std::span<const double> x, std::span<const double> y,
                     std::span<double> h) const {
  grid_.interpolate(gp_.data(), x, y, h);
}

// Eq. 5.3, potential part: (c0/2) dx^2 sum_ij h_ij g_ij.
double HpmModel::potential_energy(const Particles&) const {
  double s = 0;
  for (std::size_t q = 0; q < h_.size(); ++q) s += h_[q] * g_[q];
  return 0.5 * phys_.c0 * dx_ * dx_ * s;
}

}  // namespace kelvin
