// HPM field evaluation: spread -> smooth -> interpolate / analytic gradient (paper section 5,
// METHOD 2). See hpm_model.hpp for the equations.
#include "solver/hpm/hpm_model.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "solver/bspline.hpp"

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
      h_(static_cast<std::size_t>(n_) * n_, 0.0),
      g_(static_cast<std::size_t>(n_) * n_, 0.0),
      np_(n_ + 3),
      hp_(static_cast<std::size_t>(np_) * np_, 0.0),
      gp_(static_cast<std::size_t>(np_) * np_, 0.0),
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

double HpmModel::grid_coord(double x, double origin) const {
  double s = (x - origin) / dx_;
  if (s >= 0 && s < n_) return s;  // the common case: massive particles are kept in the box
  if (!std::isfinite(s)) throw std::domain_error("HPM: non-finite particle or tracer position");
  s -= n_ * std::floor(s / n_);
  return s < n_ ? s : 0.0;  // s == n after rounding a tiny negative: the same point periodically
}

// Padded copy with periodic halo: dst[P][Q] = src[(P-1) mod n][(Q-1) mod n].
void HpmModel::fill_padded(const std::vector<double>& src, std::vector<double>& dst) const {
  for (int P = 0; P < np_; ++P) {
    const double* row = src.data() + static_cast<std::size_t>(fold(P - 1, n_)) * n_;
    double* out = dst.data() + static_cast<std::size_t>(P) * np_;
    for (int Q = 0; Q < np_; ++Q) out[Q] = row[fold(Q - 1, n_)];
  }
}

// Step 1: h_ij = dx^-2 sum_k m_k psi_ij(X_k), accumulated on the padded grid and then folded.
// s in [0, n) has floor ix in [0, n-1]; its nodes ix-1..ix+2 are padded rows ix..ix+3.
void HpmModel::spread(const Particles& p) {
  std::fill(hp_.begin(), hp_.end(), 0.0);
  const double inv_area = 1.0 / (dx_ * dx_);
  const std::size_t np = p.size();
  double wx[4], wy[4], dwx[4], dwy[4];
  for (std::size_t k = 0; k < np; ++k) {
    const double sx = grid_coord(p.x[k], phys_.x0), sy = grid_coord(p.y[k], phys_.y0);
    const int ix = static_cast<int>(sx), iy = static_cast<int>(sy);  // floor: s >= 0
    CubicBSpline::weights(sx - ix, wx, dwx);
    CubicBSpline::weights(sy - iy, wy, dwy);
    const double mk = p.m[k] * inv_area;
    double* base = hp_.data() + static_cast<std::size_t>(ix) * np_ + iy;
    for (int a = 0; a < 4; ++a) {
      double* row = base + static_cast<std::size_t>(a) * np_;
      const double ma = mk * wx[a];
      for (int b = 0; b < 4; ++b) row[b] += ma * wy[b];
    }
  }
  std::fill(h_.begin(), h_.end(), 0.0);
  for (int P = 0; P < np_; ++P) {
    double* row = h_.data() + static_cast<std::size_t>(fold(P - 1, n_)) * n_;
    const double* in = hp_.data() + static_cast<std::size_t>(P) * np_;
    for (int Q = 0; Q < np_; ++Q) row[fold(Q - 1, n_)] += in[Q];
  }
}

// Step 2: g = S h in Fourier space; the symbol carries the 1/n^2 of the FFT round trip.
void HpmModel::smooth() {
  std::copy(h_.begin(), h_.end(), fft_.real());
  fft_.forward();
  std::complex<double>* spec = fft_.spectrum();
  const std::size_t ns = symbol_.size();
  for (std::size_t q = 0; q < ns; ++q) spec[q] *= symbol_[q];
  fft_.backward();
  std::copy(fft_.real(), fft_.real() + g_.size(), g_.begin());
  fill_padded(g_, gp_);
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
    fill_padded(gdx_, gdxp_);
    fill_padded(gdy_, gdyp_);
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

// Step 4: grad hbar(x) = dx^-1 sum_ij g_ij (B'(sx - i) B(sy - j), B(sx - i) B'(sy - j)).
void HpmModel::gradient(std::span<const double> x, std::span<const double> y,
                        std::span<double> gx, std::span<double> gy) const {
  const std::size_t np = x.size();
  const double inv_dx = 1.0 / dx_;
  double wx[4], wy[4], dwx[4], dwy[4];
  for (std::size_t k = 0; k < np; ++k) {
    const double sx = grid_coord(x[k], phys_.x0), sy = grid_coord(y[k], phys_.y0);
    const int ix = static_cast<int>(sx), iy = static_cast<int>(sy);
    CubicBSpline::weights(sx - ix, wx, dwx);
    CubicBSpline::weights(sy - iy, wy, dwy);
    const std::size_t off = static_cast<std::size_t>(ix) * np_ + iy;
    double ax = 0, ay = 0;
    if (!grid_gradient_force_) {
      const double* base = gp_.data() + off;
      for (int a = 0; a < 4; ++a) {
        const double* row = base + static_cast<std::size_t>(a) * np_;
        double r0 = 0, r1 = 0;
        for (int b = 0; b < 4; ++b) {
          r0 += row[b] * wy[b];
          r1 += row[b] * dwy[b];
        }
        ax += dwx[a] * r0;
        ay += wx[a] * r1;
      }
      gx[k] = ax * inv_dx;
      gy[k] = ay * inv_dx;
    } else {
      // Negative control: interpolate the centred grid differences with psi.
      for (int a = 0; a < 4; ++a) {
        const double* rx = gdxp_.data() + off + static_cast<std::size_t>(a) * np_;
        const double* ry = gdyp_.data() + off + static_cast<std::size_t>(a) * np_;
        double r0 = 0, r1 = 0;
        for (int b = 0; b < 4; ++b) {
          r0 += rx[b] * wy[b];
          r1 += ry[b] * wy[b];
        }
        ax += wx[a] * r0;
        ay += wx[a] * r1;
      }
      gx[k] = ax;
      gy[k] = ay;
    }
  }
}

// Step 3: hbar(x) = sum_ij g_ij psi_ij(x).
void HpmModel::depth(std::span<const double> x, std::span<const double> y,
                     std::span<double> h) const {
  double wx[4], wy[4], dwx[4], dwy[4];
  for (std::size_t k = 0; k < x.size(); ++k) {
    const double sx = grid_coord(x[k], phys_.x0), sy = grid_coord(y[k], phys_.y0);
    const int ix = static_cast<int>(sx), iy = static_cast<int>(sy);
    CubicBSpline::weights(sx - ix, wx, dwx);
    CubicBSpline::weights(sy - iy, wy, dwy);
    const double* base = gp_.data() + static_cast<std::size_t>(ix) * np_ + iy;
    double s = 0;
    for (int a = 0; a < 4; ++a) {
      const double* row = base + static_cast<std::size_t>(a) * np_;
      double r = 0;
      for (int b = 0; b < 4; ++b) r += row[b] * wy[b];
      s += wx[a] * r;
    }
    h[k] = s;
  }
}

// Eq. 5.3, potential part: (c0/2) dx^2 sum_ij h_ij g_ij.
double HpmModel::potential_energy(const Particles&) const {
  double s = 0;
  for (std::size_t q = 0; q < h_.size(); ++q) s += h_[q] * g_[q];
  return 0.5 * phys_.c0 * dx_ * dx_ * s;
}

}  // namespace kelvin
