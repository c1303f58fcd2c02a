// Sub-flows and integrators of METHOD 3. See integrators.hpp.
#include "solver/integrators.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "solver/rotate_kernel.hpp"

namespace kelvin {

System::System(const Physics& ph, Model& mdl, Particles& p, Tracers& t, const Controls& c)
    : phys(ph), model(&mdl), massive(&p), tracers(&t), controls(c) {
  gx.resize(p.size());
  gy.resize(p.size());
  tgx.resize(t.size());
  tgy.resize(t.size());
}

void System::sort_for_locality() {
  Particles& p = *massive;
  if (!model->locality_order(p, order)) return;
  const std::size_t n = p.size();
  if (order.size() != n) throw std::logic_error("locality order of the wrong size");
  if (p.id.empty()) {
    p.id.resize(n);
    for (std::size_t k = 0; k < n; ++k) p.id[k] = k;
  }
  permute_scratch.resize(n);
  for (std::vector<double>* a : {&p.x, &p.y, &p.u, &p.v, &p.m}) {
    for (std::size_t k = 0; k < n; ++k) permute_scratch[k] = (*a)[order[k]];
    a->swap(permute_scratch);
  }
  id_scratch.resize(n);
  for (std::size_t k = 0; k < n; ++k) id_scratch[k] = p.id[order[k]];
  p.id.swap(id_scratch);
  stage_p = Particles{};  // RK4 copies the masses into its stage state once: copy them again
  positions_changed();
  ++sorts;
}

void System::ensure_field() {
  if (field_current) return;
  if (sort_due) {
    sort_due = false;
    sort_for_locality();
  }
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
    kick_sweep(n, p.u.data(), p.v.data(), gx.data(), gy.data(), a);  // rotate_kernel.hpp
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
// With `kick` (gradients gx, gy and a = tau_kick c0) the velocities first take the kick
// u - a g, the same values as kick_set before a separate rotation, one sweep fewer.
// With `wrap` the new positions are folded into the box in the same pass (see fold_once8).
struct KickIn {
  const double* gx;
  const double* gy;
  double a;
};

// The sweep itself, as SIMD kernels, is in rotate_kernel.{hpp,cpp} (rotate_range, rotate_sweep).

RotateCoeffs rotate_coeffs(double tau, double f0, const Physics* wrap, const KickIn* kick) {
  const double th = f0 * tau;
  const double c = std::cos(th), s = std::sin(th);
  const double S = f0 != 0 ? s / f0 : tau;
  const double sh = std::sin(0.5 * th);
  const double C = f0 != 0 ? 2 * sh * sh / f0 : 0.0;
  RotateCoeffs k{kick ? kick->a : 0.0, c, s, S, C, 0.0, 0.0, 0.0};
  if (wrap) {
    k.L = wrap->L;
    k.x0 = wrap->x0;
    k.y0 = wrap->y0;
  }
  return k;
}

void rotate_set(Particles& p, double tau, double f0, const Physics* wrap, const KickIn* kick = nullptr) {
  const RotateCoeffs k = rotate_coeffs(tau, f0, wrap, kick);
  const std::size_t n = p.size();
  double *px = p.x.data(), *py = p.y.data(), *pu = p.u.data(), *pv = p.v.data();
  if (kick) {
    if (wrap) rotate_sweep<true, true>(n, px, py, pu, pv, kick->gx, kick->gy, k, wrap);
    else rotate_sweep<true, false>(n, px, py, pu, pv, kick->gx, kick->gy, k, wrap);
  } else {
    if (wrap) rotate_sweep<false, true>(n, px, py, pu, pv, nullptr, nullptr, k, wrap);
    else rotate_sweep<false, false>(n, px, py, pu, pv, nullptr, nullptr, k, wrap);
  }
}

// rotate_set's kick, rotation and wrap of p over tau as a move for the model's sweeps
// (Model::update_moving, Model::gradient_kick): rotate_range on each range it is given.
Model::MoveRange kick_rotate_move(Particles& p, double tau, double f0, const Physics* wrap, const KickIn& kick) {
  const RotateCoeffs k = rotate_coeffs(tau, f0, wrap, &kick);
  double *px = p.x.data(), *py = p.y.data(), *pu = p.u.data(), *pv = p.v.data();
  const double *gx = kick.gx, *gy = kick.gy;
  return [=](std::size_t i0, std::size_t i1) {
    if (wrap) rotate_range<true, true>(i0, i1, px, py, pu, pv, gx, gy, k, wrap);
    else rotate_range<true, false>(i0, i1, px, py, pu, pv, gx, gy, k, wrap);
  };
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
  const bool ec = s.controls.explicit_coriolis;
  if (!s.gradients_current && !ec) {
    // The gradients are computed here anyway: the kick rides along in the same sweep when the
    // model can fuse them (Model::gradient_kick; the values of evaluate_gradients() then
    // kick_set()). A model that cannot falls through to those two below.
    s.ensure_field();
    const double a = tau * s.phys.c0;
    Particles& t = s.tracers->p;
    if (s.model->gradient_kick(s.massive->x, s.massive->y, s.gx, s.gy, s.massive->u, s.massive->v, a)) {
      if (t.size() > 0 && !s.model->gradient_kick(t.x, t.y, s.tgx, s.tgy, t.u, t.v, a))
        throw std::logic_error("a model fused the particles' kick but not the tracers'");
      s.gradients_current = true;
      return;
    }
  }
  s.evaluate_gradients();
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

namespace {

// The massive particles' part of kick_rotate. When no sort is due, their sweep rides along the
// field rebuild that follows (Model::update_moving; HPM moves each range just before spreading
// it), so the field is current afterwards. A due sort keeps the two apart: it reorders the
// particles between them.
void kick_rotate_massive(System& s, double a, double tau) {
  const double f0 = s.phys.f0;
  const Physics* wrap = s.phys.periodic ? &s.phys : nullptr;
  const KickIn km{s.gx.data(), s.gy.data(), a};
  if (!s.sort_due && s.model->update_moving(*s.massive, kick_rotate_move(*s.massive, tau, f0, wrap, km))) {
    s.positions_changed();
    s.field_current = true;
    ++s.field_updates;
    return;
  }
  rotate_set(*s.massive, tau, f0, wrap, &km);
  s.positions_changed();
}

}  // namespace

// K(tau_kick) then R(tau) in one sweep per set: the values of kick() followed by
// drift_rotate(), without the explicit-Coriolis control (kick_set's other branch).
void kick_rotate(System& s, double tau_kick, double tau) {
  s.evaluate_gradients();
  const double a = tau_kick * s.phys.c0;
  const KickIn kt{s.tgx.data(), s.tgy.data(), a};
  rotate_set(s.tracers->p, tau, s.phys.f0, s.controls.wrap_tracers && s.phys.periodic ? &s.phys : nullptr, &kt);
  kick_rotate_massive(s, a, tau);
}

// The tracers' sweep of kick_rotate rides along their gather in the second kick when the model
// fuses gradient and kick (Model::gradient_kick with a move: each range is kicked and rotated
// just before its gradients are taken). Tracers do not enter the field, so their move can wait.
void kick_rotate_kick(System& s, double tau_kick, double tau) {
  s.evaluate_gradients();
  const double a = tau_kick * s.phys.c0, f0 = s.phys.f0;
  const Physics* twrap = s.controls.wrap_tracers && s.phys.periodic ? &s.phys : nullptr;
  const KickIn kt{s.tgx.data(), s.tgy.data(), a};
  Particles& t = s.tracers->p;
  kick_rotate_massive(s, a, tau);
  s.ensure_field();
  Particles& p = *s.massive;
  if (s.model->gradient_kick(p.x, p.y, s.gx, s.gy, p.u, p.v, a)) {
    const Model::MoveRange move = kick_rotate_move(t, tau, f0, twrap, kt);
    if (t.size() > 0 && !s.model->gradient_kick(t.x, t.y, s.tgx, s.tgy, t.u, t.v, a, &move))
      throw std::logic_error("a model fused the particles' kick but not the tracers'");
    s.gradients_current = true;
    return;
  }
  // The model does not fuse: the tracers move now, and kick() takes the two loops.
  rotate_set(t, tau, f0, twrap, &kt);
  s.gradients_current = false;
  kick(s, tau_kick);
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
// Without the explicit-Coriolis control the sweeps are fused (kick_rotate_kick).
void step_strang(System& s, double dt) {
  if (s.controls.explicit_coriolis) {
    kick(s, 0.5 * dt);
    drift_rotate(s, dt);
    kick(s, 0.5 * dt);
  } else {
    kick_rotate_kick(s, 0.5 * dt, dt);
  }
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
