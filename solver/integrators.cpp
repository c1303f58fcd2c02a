// Sub-flows and integrators of METHOD 3. See integrators.hpp.
#include "solver/integrators.hpp"

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

namespace kelvin {

System::System(const Physics& ph, Model& mdl, Particles& p, Tracers& t, const Controls& c)
    : phys(ph), model(&mdl), massive(&p), tracers(&t), controls(c) {
  gx.resize(p.size());
  gy.resize(p.size());
  tgx.resize(t.size());
  tgy.resize(t.size());
}

void System::ensure_field() {
  if (field_current) return;
  model->update(*massive);
  field_current = true;
  ++field_updates;
}

void System::evaluate_gradients() {
  if (gradients_current) return;
  ensure_field();
  model->gradient(massive->x, massive->y, gx, gy);
  if (tracers->size() > 0) model->gradient(tracers->p.x, tracers->p.y, tgx, tgy);
  gradients_current = true;
}

namespace {

// The per-particle loops below are element-wise: each particle is updated by one thread from
// its own values, so the results do not depend on the thread count. Small sets stay serial.
[[maybe_unused]] constexpr std::size_t kParallelMin = 4096;

void kick_set(Particles& p, const std::vector<double>& gx, const std::vector<double>& gy,
              double tau, double c0, double f0, bool explicit_coriolis) {
  const std::size_t n = p.size();
  const double a = tau * c0;
  if (!explicit_coriolis) {
    double* __restrict pu = p.u.data();
    double* __restrict pv = p.v.data();
    const double* __restrict ax = gx.data();
    const double* __restrict ay = gy.data();
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
    for (std::size_t k = 0; k < n; ++k) {
      pu[k] -= a * ax[k];
      pv[k] -= a * ay[k];
    }
  } else {
    // Negative control: forward-Euler Coriolis inside the kick, -f0 J u = (f0 v, -f0 u).
    const double b = tau * f0;
    for (std::size_t k = 0; k < n; ++k) {
      const double u = p.u[k], v = p.v[k];
      p.u[k] = u - a * gx[k] + b * v;
      p.v[k] = v - a * gy[k] - b * u;
    }
  }
}

// Exact inertial-circle flow over tau (METHOD 3). With c = cos(f0 tau), s = sin(f0 tau):
// Q = [[c, s], [-s, c]] and (I - Q) J^-1 / f0 = [[S, C], [-C, S]] with S = s / f0,
// C = (1 - c) / f0 = 2 sin^2(f0 tau / 2) / f0 (no cancellation; both -> tau, 0 as f0 -> 0).
// With `wrap` the new positions are folded into the box in the same pass (the same values
// as a separate wrap_set afterwards, one sweep over the arrays fewer).
void rotate_set(Particles& p, double tau, double f0, const Physics* wrap) {
  const double th = f0 * tau;
  const double c = std::cos(th), s = std::sin(th);
  const double S = f0 != 0 ? s / f0 : tau;
  const double sh = std::sin(0.5 * th);
  const double C = f0 != 0 ? 2 * sh * sh / f0 : 0.0;
  const std::size_t n = p.size();
  double* __restrict px = p.x.data();
  double* __restrict py = p.y.data();
  double* __restrict pu = p.u.data();
  double* __restrict pv = p.v.data();
  if (!wrap) {
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
    for (std::size_t k = 0; k < n; ++k) {
      const double u = pu[k], v = pv[k];
      px[k] += S * u + C * v;
      py[k] += -C * u + S * v;
      pu[k] = c * u + s * v;
      pv[k] = -s * u + c * v;
    }
    return;
  }
  // Branch-free wrap (it vectorises): x - L floor((x - x0) / L) is x itself inside the box,
  // the same value Physics::wrap_x returns there.
  const double L = wrap->L, x0 = wrap->x0, y0 = wrap->y0;
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (std::size_t k = 0; k < n; ++k) {
    const double u = pu[k], v = pv[k];
    const double x = px[k] + (S * u + C * v), y = py[k] + (-C * u + S * v);
    px[k] = x - L * std::floor((x - x0) / L);
    py[k] = y - L * std::floor((y - y0) / L);
    pu[k] = c * u + s * v;
    pv[k] = -s * u + c * v;
  }
}

void drift_set(Particles& p, double tau) {
  const std::size_t n = p.size();
  for (std::size_t k = 0; k < n; ++k) {
    p.x[k] += tau * p.u[k];
    p.y[k] += tau * p.v[k];
  }
}

void wrap_set(Particles& p, const Physics& ph) {
  const std::size_t n = p.size();
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (std::size_t k = 0; k < n; ++k) {
    p.x[k] = ph.wrap_x(p.x[k]);
    p.y[k] = ph.wrap_y(p.y[k]);
  }
}

// After positions change: massive particles are folded back into the box (periodic), tracers
// stay unwrapped unless the wrap_tracers control is on; the field is stale.
void after_move(System& s) {
  if (s.phys.periodic) {
    wrap_set(*s.massive, s.phys);
    if (s.controls.wrap_tracers) wrap_set(s.tracers->p, s.phys);
  }
  s.positions_changed();
}

}  // namespace

void kick(System& s, double tau) {
  s.evaluate_gradients();
  const bool ec = s.controls.explicit_coriolis;
  kick_set(*s.massive, s.gx, s.gy, tau, s.phys.c0, s.phys.f0, ec);
  kick_set(s.tracers->p, s.tgx, s.tgy, tau, s.phys.c0, s.phys.f0, ec);
}

void drift_rotate(System& s, double tau) {
  const double f0 = s.controls.explicit_coriolis ? 0.0 : s.phys.f0;
  const Physics* wrap = s.phys.periodic ? &s.phys : nullptr;
  rotate_set(*s.massive, tau, f0, wrap);
  rotate_set(s.tracers->p, tau, f0, s.controls.wrap_tracers ? wrap : nullptr);
  s.positions_changed();  // what after_move does, the wrapping done above
}

void drift(System& s, double tau) {
  drift_set(*s.massive, tau);
  drift_set(s.tracers->p, tau);
  after_move(s);
}

namespace {
// u' = (I + b J)^-1 [(I - b J) u - tau c0 g],  b = tau f0 / 2  (implicit midpoint in u).
// (I + bJ)^-1 = (I - bJ) / (1 + b^2).
void kick_cn_set(Particles& p, const std::vector<double>& gx, const std::vector<double>& gy,
                 double tau, double c0, double f0) {
  const double b = 0.5 * tau * f0;
  const double inv = 1.0 / (1.0 + b * b);
  const double a = tau * c0;
  const std::size_t n = p.size();
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (std::size_t k = 0; k < n; ++k) {
    // r = (I - bJ) u - a g, with J u = (-v, u)
    const double rx = p.u[k] + b * p.v[k] - a * gx[k];
    const double ry = p.v[k] - b * p.u[k] - a * gy[k];
    // u' = (I - bJ) r / (1 + b^2)
    p.u[k] = (rx + b * ry) * inv;
    p.v[k] = (ry - b * rx) * inv;
  }
}
}  // namespace

void kick_implicit_coriolis(System& s, double tau) {
  s.evaluate_gradients();
  if (s.controls.explicit_coriolis) {
    kick_set(*s.massive, s.gx, s.gy, tau, s.phys.c0, s.phys.f0, true);
    kick_set(s.tracers->p, s.tgx, s.tgy, tau, s.phys.c0, s.phys.f0, true);
    return;
  }
  kick_cn_set(*s.massive, s.gx, s.gy, tau, s.phys.c0, s.phys.f0);
  kick_cn_set(s.tracers->p, s.tgx, s.tgy, tau, s.phys.c0, s.phys.f0);
}

namespace {

// Strang splitting K(dt/2) R(dt) K(dt/2): symplectic, symmetric, second order (METHOD 3).
void step_strang(System& s, double dt) {
  kick(s, 0.5 * dt);
  drift_rotate(s, dt);
  kick(s, 0.5 * dt);
}

// Stormer-Verlet with the Coriolis term implicit (midpoint) in each half kick:
// K_cn(dt/2) D(dt) K_cn(dt/2). Symmetric, second order.
void step_verlet(System& s, double dt) {
  kick_implicit_coriolis(s, 0.5 * dt);
  drift(s, dt);
  kick_implicit_coriolis(s, 0.5 * dt);
}

// Yoshida's symmetric triple jump of the Strang step: fourth order.
void step_yoshida(System& s, double dt) {
  const double cbrt2 = std::cbrt(2.0);
  const double w1 = 1.0 / (2.0 - cbrt2);
  const double w0 = -cbrt2 / (2.0 - cbrt2);
  step_strang(s, w1 * dt);
  step_strang(s, w0 * dt);
  step_strang(s, w1 * dt);
}

// Classical RK4 on dX/dt = u, du/dt = -c0 grad hbar(X) - f0 J u, for particles and tracers.
// Not symplectic: the non-symplectic contrast of the energy study. Ignores the controls.
void rk4_rhs(System& s, const Particles& p, const Particles& t, Particles& kp, Particles& kt) {
  s.model->update(p);
  ++s.field_updates;
  s.model->gradient(p.x, p.y, s.gx, s.gy);
  if (t.size() > 0) s.model->gradient(t.x, t.y, s.tgx, s.tgy);
  const double c0 = s.phys.c0, f0 = s.phys.f0;
  auto fill = [&](const Particles& q, const std::vector<double>& gx, const std::vector<double>& gy,
                  Particles& k) {
    for (std::size_t i = 0; i < q.size(); ++i) {
      k.x[i] = q.u[i];
      k.y[i] = q.v[i];
      k.u[i] = -c0 * gx[i] + f0 * q.v[i];
      k.v[i] = -c0 * gy[i] - f0 * q.u[i];
    }
  };
  fill(p, s.gx, s.gy, kp);
  fill(t, s.tgx, s.tgy, kt);
}

// dst = base + h * k (positions and velocities; masses copied once at sizing)
void axpy(Particles& dst, const Particles& base, double h, const Particles& k) {
  for (std::size_t i = 0; i < base.size(); ++i) {
    dst.x[i] = base.x[i] + h * k.x[i];
    dst.y[i] = base.y[i] + h * k.y[i];
    dst.u[i] = base.u[i] + h * k.u[i];
    dst.v[i] = base.v[i] + h * k.v[i];
  }
}
void accumulate(Particles& acc, double h, const Particles& k) {
  for (std::size_t i = 0; i < acc.size(); ++i) {
    acc.x[i] += h * k.x[i];
    acc.y[i] += h * k.y[i];
    acc.u[i] += h * k.u[i];
    acc.v[i] += h * k.v[i];
  }
}

void step_rk4(System& s, double dt) {
  Particles& P = *s.massive;
  Particles& T = s.tracers->p;
  if (s.stage_p.size() != P.size()) {
    s.stage_p = P;  // copies masses
    s.stage_k1.resize(P.size(), false);
    s.stage_k2.resize(P.size(), false);
  }
  if (s.stage_t.size() != T.size()) {
    s.stage_t.resize(T.size(), false);
    s.stage_t1.resize(T.size(), false);
    s.stage_t2.resize(T.size(), false);
  }
  // Low-storage arrangement: stage state in stage_p/stage_t, slope in k1/t1, and the
  // increment sum (dt/6)(k1 + 2k2 + 2k3 + k4) accumulated into k2/t2 as offsets from y_n.
  Particles& Yp = s.stage_p; Particles& Yt = s.stage_t;
  Particles& Kp = s.stage_k1; Particles& Kt = s.stage_t1;
  Particles& Ap = s.stage_k2; Particles& At = s.stage_t2;
  auto zero = [](Particles& a) {
    std::fill(a.x.begin(), a.x.end(), 0.0); std::fill(a.y.begin(), a.y.end(), 0.0);
    std::fill(a.u.begin(), a.u.end(), 0.0); std::fill(a.v.begin(), a.v.end(), 0.0);
  };
  zero(Ap); zero(At);
  const std::array<double, 4> c = {0.0, 0.5, 0.5, 1.0};  // stage offsets
  const std::array<double, 4> b = {1.0 / 6, 1.0 / 3, 1.0 / 3, 1.0 / 6};
  for (int st = 0; st < 4; ++st) {
    const Particles* ybase_p = &P;
    const Particles* ybase_t = &T;
    if (st > 0) {
      axpy(Yp, P, c[st] * dt, Kp);
      axpy(Yt, T, c[st] * dt, Kt);
      ybase_p = &Yp;
      ybase_t = &Yt;
    }
    rk4_rhs(s, *ybase_p, *ybase_t, Kp, Kt);
    accumulate(Ap, b[st] * dt, Kp);
    accumulate(At, b[st] * dt, Kt);
  }
  accumulate(P, 1.0, Ap);
  accumulate(T, 1.0, At);
  after_move(s);
}

constexpr std::array<IntegratorInfo, 4> kRegistry = {{
    {"strang", 2, true, true, 1,
     "Strang splitting K(dt/2) R(dt) K(dt/2) with the exact inertial-circle flow R (default)",
     step_strang},
    {"verlet", 2, false, true, 1,
     "Stormer-Verlet K(dt/2) D(dt) K(dt/2), Coriolis implicit (midpoint) in the half kicks",
     step_verlet},
    {"yoshida", 4, true, true, 3,
     "Yoshida's symmetric triple jump of the Strang step", step_yoshida},
    {"rk4", 4, false, false, 4,
     "classical Runge-Kutta 4 on the full ODE: the non-symplectic contrast", step_rk4},
}};

}  // namespace

std::span<const IntegratorInfo> integrator_registry() { return kRegistry; }

const IntegratorInfo& find_integrator(std::string_view name) {
  for (const auto& it : kRegistry)
    if (it.name == name) return it;
  std::string known;
  for (const auto& it : kRegistry) known += (known.empty() ? "" : ", ") + std::string(it.name);
  throw std::invalid_argument("unknown integrator '" + std::string(name) + "' (known: " + known + ")");
}

}  // namespace kelvin
