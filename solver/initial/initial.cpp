#include "solver/initial/initial.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>

namespace kelvin {

namespace {
constexpr double kTwoPi = 2 * std::numbers::pi;
bool is_vortex(InitialKind k) { return k == InitialKind::two_vortex || k == InitialKind::gaussian_vortex; }
}  // namespace

VortexDepth::VortexDepth(const Physics& phys, const InitialOptions& opt) : phys_(phys) {
  const double kk = kTwoPi / phys.L;
  // exp(-sigma^2 k^2 / 2) < e^-40 beyond k = sqrt(80) / sigma.
  // Clamped in floating point before the conversion (a NaN, infinite or negative ratio, from a
  // sigma or L no validation stopped, must not reach the cast).
  const double k_needed = std::ceil(std::sqrt(80.0) / opt.sigma / kk);
  K_ = k_needed >= 1 ? (k_needed < 512 ? static_cast<int>(k_needed) : 512) : 1;
  const int w = 2 * K_ + 1;
  coef_.assign(static_cast<std::size_t>(w) * w, {0.0, 0.0});
  const double f0 = opt.balance_f0_or(phys.f0);  // the balance's Coriolis parameter
  const double LR2 = phys.c0 * phys.H / (f0 * f0);
  const double s2 = opt.sigma * opt.sigma;
  const double ghat0 = kTwoPi * s2 / (phys.L * phys.L);  // Fourier coefficient of G at k = 0
  for (int mx = -K_; mx <= K_; ++mx)
    for (int my = -K_; my <= K_; ++my) {
      if (mx == 0 && my == 0) continue;
      const double kx = kk * mx, ky = kk * my, k2 = kx * kx + ky * ky;
      std::complex<double> shift = 0;
      for (const auto& c : opt.centres) shift += std::polar(1.0, -(kx * c[0] + ky * c[1]));
      const std::complex<double> qhat = opt.q_amp * f0 * ghat0 * std::exp(-0.5 * s2 * k2) * shift;
      coef_[static_cast<std::size_t>(mx + K_) * w + (my + K_)] = -(f0 / phys.c0) * qhat / (k2 + 1.0 / LR2);
    }
  ex_.resize(w);
  ey_.resize(w);
}

double VortexDepth::eta(double x, double y) const {
  const double kk = kTwoPi / phys_.L;
  const int w = 2 * K_ + 1;
  for (int m = -K_; m <= K_; ++m) {
    ex_[m + K_] = std::polar(1.0, kk * m * x);
    ey_[m + K_] = std::polar(1.0, kk * m * y);
  }
  double s = 0;
  for (int a = 0; a < w; ++a) {
    std::complex<double> row = 0;
    const std::complex<double>* c = coef_.data() + static_cast<std::size_t>(a) * w;
    for (int b = 0; b < w; ++b) row += c[b] * ey_[b];
    s += (row * ex_[a]).real();
  }
  return s;
}

void VortexDepth::grad_eta(double x, double y, double& gx, double& gy) const {
  const double kk = kTwoPi / phys_.L;
  const int w = 2 * K_ + 1;
  for (int m = -K_; m <= K_; ++m) {
    ex_[m + K_] = std::polar(1.0, kk * m * x);
    ey_[m + K_] = std::polar(1.0, kk * m * y);
  }
  // d/dx Re sum c e^{i k.x} = Re sum i kx c e^{i k.x}; likewise d/dy.
  std::complex<double> sx = 0, sy = 0;
  for (int a = 0; a < w; ++a) {
    std::complex<double> row = 0, row_y = 0;
    const std::complex<double>* c = coef_.data() + static_cast<std::size_t>(a) * w;
    for (int b = 0; b < w; ++b) {
      const std::complex<double> t = c[b] * ey_[b];
      row += t;
      row_y += t * (kk * (b - K_));
    }
    sx += row * ex_[a] * (kk * (a - K_));
    sy += row_y * ex_[a];
  }
  const std::complex<double> i(0.0, 1.0);
  gx = (i * sx).real();
  gy = (i * sy).real();
}

double initial_depth(const RunConfig& cfg, const VortexDepth* vortex, double x, double y) {
  const Physics& ph = cfg.physics;
  const auto& ic = cfg.initial;
  switch (ic.kind) {
    case InitialKind::two_vortex:
    case InitialKind::gaussian_vortex: return ph.H + vortex->eta(x, y);
    case InitialKind::wave: {
      const double kx = kTwoPi * ic.mode[0] / ph.L, ky = kTwoPi * ic.mode[1] / ph.L;
      return ph.H + ic.amplitude * std::cos(kx * x + ky * y);
    }
    case InitialKind::taylor_green:
    case InitialKind::rest: return ph.H;
  }
  return ph.H;
}

namespace {
// Lattice positions, masses h0 dA, and the smallest h0 over the particles (NaN first if one is not finite).
Particles lattice_with_depth(const RunConfig& cfg, DepthMinimum& low) {
  const Physics& ph = cfg.physics;
  const int n = cfg.n_side;
  const double dp = ph.L / n;
  std::optional<VortexDepth> vortex;
  if (is_vortex(cfg.initial.kind)) vortex.emplace(ph, cfg.initial);
  Particles p;
  p.resize(static_cast<std::size_t>(n) * n, true);
  low = {INFINITY, 0, 0};
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const std::size_t k = static_cast<std::size_t>(i) * n + j;
      p.x[k] = ph.x0 + (i + 0.5) * dp;
      p.y[k] = ph.y0 + (j + 0.5) * dp;
      const double h = initial_depth(cfg, vortex ? &*vortex : nullptr, p.x[k], p.y[k]);
      if (!std::isfinite(h)) {
        if (!std::isnan(low.h)) low = {NAN, p.x[k], p.y[k]};
      } else if (h < low.h) {
        low = {h, p.x[k], p.y[k]};
      }
      p.m[k] = h * dp * dp;
    }
  return p;
}
}  // namespace

const char* initial_depth_key(const RunConfig& cfg) {
  if (is_vortex(cfg.initial.kind)) return "initial.q_amp";
  if (cfg.initial.kind == InitialKind::wave) return "initial.amplitude";
  return "physics.H";
}

std::string initial_depth_problem(const RunConfig& cfg, const DepthMinimum& m) {
  if (!std::isfinite(m.h) || !std::isfinite(m.x) || !std::isfinite(m.y)) {
    char b[256];
    std::snprintf(b, sizeof b,
                  "the initial depth h0 is not finite at a particle (h0 = %g at (%g, %g)): domain.L = %g, "
                  "physics.f0 = %g, physics.c0 = %g, physics.H = %g and %s leave double precision",
                  m.h, m.x, m.y, cfg.physics.L, cfg.physics.f0, cfg.physics.c0, cfg.physics.H, initial_depth_key(cfg));
    return b;
  }
  auto num = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.6g", v);
    return std::string(b);
  };
  const char* key = initial_depth_key(cfg);
  const double value = is_vortex(cfg.initial.kind)             ? cfg.initial.q_amp
                       : cfg.initial.kind == InitialKind::wave ? cfg.initial.amplitude
                                                               : cfg.physics.H;
  return std::string(key) + " = " + num(value) + " gives an initial depth h0 = " + num(m.h) + " at the particle (" +
         num(m.x) + ", " + num(m.y) + "): every initial state needs h0 > 0 and finite at every particle (its mass is " +
         "h0 dA); make |" + key + "| smaller (or physics.H larger)";
}

DepthMinimum initial_depth_minimum(const RunConfig& cfg) {
  DepthMinimum low;
  (void)lattice_with_depth(cfg, low);
  return low;
}

Particles make_lattice(const RunConfig& cfg) {
  DepthMinimum low;
  Particles p = lattice_with_depth(cfg, low);
  if (!(low.h > 0)) throw InitialStateError(initial_depth_problem(cfg, low));
  return p;
}

namespace {
// Analytic velocity of the wave / Taylor-Green / rest cases at (x, y).
void analytic_velocity(const RunConfig& cfg, double x, double y, double& u, double& v) {
  const Physics& ph = cfg.physics;
  const auto& ic = cfg.initial;
  u = v = 0;
  if (ic.kind == InitialKind::wave) {
    // Linear inertia-gravity wave eta = a cos(theta), theta = k.x - omega t, at t = 0:
    // u = a / (H |k|) (omega cos(theta) khat + f0 sin(theta) J khat), omega^2 = f0^2 + c0 H |k|^2.
    const double kx = kTwoPi * ic.mode[0] / ph.L, ky = kTwoPi * ic.mode[1] / ph.L;
    const double kn = std::hypot(kx, ky);
    if (kn == 0) return;
    const double omega = std::sqrt(ph.f0 * ph.f0 + ph.c0 * ph.H * kn * kn);
    const double th = kx * x + ky * y;
    const double hx = kx / kn, hy = ky / kn;  // khat; J khat = (-hy, hx)
    const double a = ic.amplitude / (ph.H * kn);
    u = a * (omega * std::cos(th) * hx - ph.f0 * std::sin(th) * hy);
    v = a * (omega * std::cos(th) * hy + ph.f0 * std::sin(th) * hx);
  } else if (ic.kind == InitialKind::taylor_green) {
    const double k = kTwoPi * ic.k_mode / ph.L;
    u = ic.U0 * std::sin(k * x) * std::cos(k * y);
    v = -ic.U0 * std::cos(k * x) * std::sin(k * y);
  }
}
}  // namespace

bool tracer_velocity_is_smooth(const RunConfig& cfg) {
  switch (cfg.initial.tracer_velocity) {
    case TracerVelocity::model: return false;
    case TracerVelocity::smooth: return true;
    case TracerVelocity::automatic: return cfg.method == MethodKind::sph;
  }
  return false;
}

void set_initial_velocities(const RunConfig& cfg, Model& model, Particles& massive, Particles& tracers) {
  if (is_vortex(cfg.initial.kind)) {
    // Geostrophic balance with the model's own depth: f0 J u = -c0 grad hbar => u = (c0/f0) J grad hbar;
    // smooth tracers: the same balance with the analytic depth h0 = H + eta (grad h0 = grad eta).
    model.update(massive);
    const double s = cfg.physics.c0 / cfg.initial.balance_f0_or(cfg.physics.f0);
    const bool smooth = tracer_velocity_is_smooth(cfg);
    std::optional<VortexDepth> vortex;
    if (smooth) vortex.emplace(cfg.physics, cfg.initial);
    for (Particles* p : {&massive, &tracers}) {
      if (p->size() == 0) continue;
      std::vector<double> gx(p->size()), gy(p->size());
      if (p == &tracers && smooth)
        for (std::size_t k = 0; k < p->size(); ++k) vortex->grad_eta(p->x[k], p->y[k], gx[k], gy[k]);
      else
        model.gradient(p->x, p->y, gx, gy);
      for (std::size_t k = 0; k < p->size(); ++k) {
        p->u[k] = -s * gy[k];  // J (gx, gy) = (-gy, gx)
        p->v[k] = s * gx[k];
      }
    }
    return;
  }
  for (Particles* p : {&massive, &tracers})
    for (std::size_t k = 0; k < p->size(); ++k) analytic_velocity(cfg, p->x[k], p->y[k], p->u[k], p->v[k]);
}

}  // namespace kelvin
