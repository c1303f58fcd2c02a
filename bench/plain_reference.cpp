// Plain scalar reference loops of HPM; see plain_reference.hpp.
#include "bench/plain_reference.hpp"

#include <cmath>

#include "solver/bspline.hpp"

namespace kelvin::bench {

namespace {

inline int fold(int i, int n) { return i < 0 ? i + n : (i >= n ? i - n : i); }

// The grid coordinate s = (x - origin) / dx folded into [0, n): node floor(s), offset t.
inline void locate(double x, double origin, double inv_dx, int n, int& i, double& t) {
  double s = (x - origin) * inv_dx;
  s -= n * std::floor(s / n);
  if (!(s < n)) s = 0.0;  // s == n after rounding a tiny negative
  i = static_cast<int>(s);
  t = s - i;
}

}  // namespace

void plain_spread(const PlainGrid& g, std::span<const double> x, std::span<const double> y,
                  std::span<const double> m, double scale, std::span<double> h) {
  for (double& v : h) v = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    int ix, iy;
    double tx, ty, wx[4], wy[4], d[4];
    locate(x[k], g.x0, g.inv_dx, g.n, ix, tx);
    locate(y[k], g.y0, g.inv_dx, g.n, iy, ty);
    CubicBSpline::weights(tx, wx, d);
    CubicBSpline::weights(ty, wy, d);
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b)
        h[static_cast<std::size_t>(fold(ix - 1 + a, g.n)) * g.n + fold(iy - 1 + b, g.n)] += scale * m[k] * wx[a] * wy[b];
  }
}

void plain_interpolate(const PlainGrid& g, std::span<const double> field, std::span<const double> x,
                       std::span<const double> y, std::span<double> out) {
  for (std::size_t k = 0; k < x.size(); ++k) {
    int ix, iy;
    double tx, ty, wx[4], wy[4], d[4];
    locate(x[k], g.x0, g.inv_dx, g.n, ix, tx);
    locate(y[k], g.y0, g.inv_dx, g.n, iy, ty);
    CubicBSpline::weights(tx, wx, d);
    CubicBSpline::weights(ty, wy, d);
    double s = 0;
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b)
        s += field[static_cast<std::size_t>(fold(ix - 1 + a, g.n)) * g.n + fold(iy - 1 + b, g.n)] * wx[a] * wy[b];
    out[k] = s;
  }
}

void plain_gradient(const PlainGrid& g, std::span<const double> field, std::span<const double> x,
                    std::span<const double> y, std::span<double> gx, std::span<double> gy) {
  for (std::size_t k = 0; k < x.size(); ++k) {
    int ix, iy;
    double tx, ty, wx[4], wy[4], dwx[4], dwy[4];
    locate(x[k], g.x0, g.inv_dx, g.n, ix, tx);
    locate(y[k], g.y0, g.inv_dx, g.n, iy, ty);
    CubicBSpline::weights(tx, wx, dwx);
    CubicBSpline::weights(ty, wy, dwy);
    double sx = 0, sy = 0;
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b) {
        const double v = field[static_cast<std::size_t>(fold(ix - 1 + a, g.n)) * g.n + fold(iy - 1 + b, g.n)];
        sx += v * dwx[a] * wy[b];
        sy += v * wx[a] * dwy[b];
      }
    gx[k] = sx * g.inv_dx;
    gy[k] = sy * g.inv_dx;
  }
}

// docs/method.md section 3: over tau the rotation flow u' = f0 J u (with x' = u) is
//   (u, v) <- (c u + s v, -s u + c v),  x += S u + C v,  y += -C u + S v,
// c = cos(f0 tau), s = sin(f0 tau), S = s / f0, C = 2 sin^2(f0 tau / 2) / f0 (S = tau, C = 0 at f0 = 0).
void plain_rotate(Particles& p, const double* gx, const double* gy, double a, double tau, double f0,
                  const Physics& ph) {
  const double th = f0 * tau, c = std::cos(th), s = std::sin(th);
  const double S = f0 != 0 ? s / f0 : tau, sh = std::sin(0.5 * th), C = f0 != 0 ? 2 * sh * sh / f0 : 0.0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    double u = p.u[k], v = p.v[k];
    if (gx) {
      u -= a * gx[k];
      v -= a * gy[k];
    }
    p.x[k] = ph.wrap_x(p.x[k] + (S * u + C * v));
    p.y[k] = ph.wrap_y(p.y[k] + (-C * u + S * v));
    p.u[k] = c * u + s * v;
    p.v[k] = -s * u + c * v;
  }
}

PlainStrang::PlainStrang(const Physics& ph, const HpmOptions& opt)
    : ph_(ph), grid_(opt.grid, ph), smoother_(ph, opt), h_(static_cast<std::size_t>(opt.grid) * opt.grid) {}

void PlainStrang::gradients(const Particles& p) {
  plain_spread(grid_, p.x, p.y, p.m, grid_.inv_dx * grid_.inv_dx, h_);  // eq. 5.1: h = dx^-2 sum m psi
  smoother_.set_grid_depth(h_);
  smoother_.smooth();
  gx_.resize(p.size());
  gy_.resize(p.size());
  plain_gradient(grid_, smoother_.smoothed_depth(), p.x, p.y, gx_, gy_);
}

// K(dt/2): u -= (dt/2) c0 grad hbar; R(dt): the rotation flow; K(dt/2) at the new positions.
// The gradients of the last kick are those of the next step's first kick (first-same-as-last).
void PlainStrang::step(Particles& p, double dt) {
  if (!current_) gradients(p);
  const double a = 0.5 * dt * ph_.c0;
  plain_rotate(p, gx_.data(), gy_.data(), a, dt, ph_.f0, ph_);
  gradients(p);
  for (std::size_t k = 0; k < p.size(); ++k) {
    p.u[k] -= a * gx_[k];
    p.v[k] -= a * gy_[k];
  }
  current_ = true;
}

}  // namespace kelvin::bench
