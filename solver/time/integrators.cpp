// Sub-flows and integrators of docs/method.md section 3. See integrators.hpp.
#include "solver/time/integrators.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "solver/diagnostics/pv.hpp"
#include "solver/time/rotate_kernel.hpp"

namespace kelvin {

System::System(const Physics& ph, Model& mdl, Particles& p, Tracers& t, const Controls& c)
    : phys(ph), model(&mdl), massive(&p), tracers(&t), controls(c) {
  gx.resize(p.size());
  gy.resize(p.size());
  tgx.resize(t.size());
  tgy.resize(t.size());
  if (controls.tracers_follow_mean_velocity)  // on the model's grid (HPM: resolution_length = dx)
    mean_velocity = std::make_shared<MeanVelocity>(ph, static_cast<int>(std::lround(ph.L / mdl.resolution_length())));
}

void System::sort_for_locality() {
  Particles& p = *massive;
  model->locality_order(p, order);
  if (order.empty()) return;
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
  if (tracers->size() > 0 && !mean_velocity) model->gradient(tracers->p.x, tracers->p.y, tgx, tgy);
  gradients_current = true;
}

namespace {

// The per-particle loops below are element-wise: each particle is updated by one thread from
// its own values, so the results do not depend on the thread count. Small sets stay serial.
[[maybe_unused]] constexpr std::size_t kParallelMin = 4096;

// How a kick treats the Coriolis term (CoriolisKick, plus none: the plain kick K).
enum class Coriolis { none, forward, backward, midpoint };

// u' = u - tau (c0 g + f0 J u*), u* as in CoriolisKick (integrators.hpp); J u = (-v, u).
void kick_set(Particles& p, const std::vector<double>& gx, const std::vector<double>& gy, double tau, double c0,
              double f0, Coriolis how) {
  const std::size_t n = p.size();
  const double a = tau * c0;
  if (how == Coriolis::none) {
    kick_sweep(n, p.u.data(), p.v.data(), gx.data(), gy.data(), a);  // rotate_kernel.hpp
  } else if (how == Coriolis::forward) {
    // -f0 J u = (f0 v, -f0 u): u' = (I - bJ) u - a g, b = tau f0.
    const double b = tau * f0;
    for (std::size_t k = 0; k < n; ++k) {
      const double u = p.u[k], v = p.v[k];
      p.u[k] = u - a * gx[k] + b * v;
      p.v[k] = v - a * gy[k] - b * u;
    }
  } else if (how == Coriolis::backward) {
    // u' = (I + bJ)^-1 r, r = u - a g, b = tau f0; (I + bJ)^-1 = (I - bJ) / (1 + b^2).
    const double b = tau * f0;
    const double inv = 1.0 / (1.0 + b * b);
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
    for (std::size_t k = 0; k < n; ++k) {
      const double rx = p.u[k] - a * gx[k];
      const double ry = p.v[k] - a * gy[k];
      p.u[k] = (rx + b * ry) * inv;
      p.v[k] = (ry - b * rx) * inv;
    }
  } else {
    // u' = (I + bJ)^-1 [(I - bJ) u - a g], b = tau f0 / 2 (implicit midpoint in u).
    const double b = 0.5 * tau * f0;
    const double inv = 1.0 / (1.0 + b * b);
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
}

// Exact inertial-circle flow over tau (docs/method.md section 3). With c = cos(f0 tau), s = sin(f0 tau):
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
    if (wrap)
      rotate_sweep<true, true>(n, px, py, pu, pv, kick->gx, kick->gy, k, wrap);
    else
      rotate_sweep<true, false>(n, px, py, pu, pv, kick->gx, kick->gy, k, wrap);
  } else {
    if (wrap)
      rotate_sweep<false, true>(n, px, py, pu, pv, nullptr, nullptr, k, wrap);
    else
      rotate_sweep<false, false>(n, px, py, pu, pv, nullptr, nullptr, k, wrap);
  }
}

// rotate_set's kick, rotation and wrap of p over tau as a move for the model's sweeps
// (FusedSweeps::update_moving, FusedSweeps::gradient_kick): rotate_range on each range it is given.
FusedSweeps::MoveRange kick_rotate_move(Particles& p, double tau, double f0, const Physics* wrap, const KickIn& kick) {
  const RotateCoeffs k = rotate_coeffs(tau, f0, wrap, &kick);
  double *px = p.x.data(), *py = p.y.data(), *pu = p.u.data(), *pv = p.v.data();
  const double *gx = kick.gx, *gy = kick.gy;
  return [=](std::size_t i0, std::size_t i1) {
    if (wrap)
      rotate_range<true, true>(i0, i1, px, py, pu, pv, gx, gy, k, wrap);
    else
      rotate_range<true, false>(i0, i1, px, py, pu, pv, gx, gy, k, wrap);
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

// Any kick: the massive particles and, in the same field, the tracers. Under the
// tracers_follow_mean_velocity control the tracers are not kicked: their velocity is set to
// u-bar(X_t) of the massive particles just kicked (MeanVelocity, pv.hpp), so that R then moves
// them with it and C_M is computed from it.
void kick_with(System& s, double tau, Coriolis how) {
  if (s.controls.explicit_coriolis) how = Coriolis::forward;
  s.evaluate_gradients();
  kick_set(*s.massive, s.gx, s.gy, tau, s.phys.c0, s.phys.f0, how);
  Particles& t = s.tracers->p;
  if (!s.mean_velocity) {
    kick_set(t, s.tgx, s.tgy, tau, s.phys.c0, s.phys.f0, how);
  } else if (t.size() > 0) {
    s.mean_velocity->update(*s.massive);
    s.mean_velocity->evaluate(t.x, t.y, t.u, t.v);
  }
}

}  // namespace

void kick(System& s, double tau) { kick_with(s, tau, Coriolis::none); }

void kick_coriolis(System& s, double tau, CoriolisKick how) {
  kick_with(s, tau,
            how == CoriolisKick::forward    ? Coriolis::forward
            : how == CoriolisKick::backward ? Coriolis::backward
                                            : Coriolis::midpoint);
}

namespace {

// R(tau) (or D(tau) with f0 = 0) when the positions move with a drift velocity w = W(X, u) of the
// model (System::drift_velocity; XSPH: docs/method.md section 2.1) instead of u:
//   dX/dt = W(X, u),  du/dt = -f0 J u.
// u still turns exactly, u(t) = Q(t) u(0). W is linear in the velocities with weights that depend
// on the positions, so with the positions frozen in the weights W(t) = Q(t) W(0) and the position
// moves by (I - Q(tau)) J^-1 W(0) / f0, the displacement of the inertial circle with W(0) in place
// of u. The weights are not frozen: the explicit midpoint rule takes them at the half-way state,
//   X_h = X_0 + (I - Q(tau/2)) J^-1 W(X_0, u_0) / f0,   u_h = Q(tau/2) u_0,
//   X_1 = X_0 + (I - Q(tau)) J^-1 Q(tau/2)^-1 W(X_h, u_h) / f0,   u_1 = Q(tau) u_0,
// second order in tau (W(X_h, u_h) turned back to t = 0 estimates the mid-step drift); with f0 = 0
// it is X_1 = X_0 + tau W(X_0 + (tau/2) W(X_0, u_0), u_0). Two evaluations of W and two rebuilds of
// its field per call. Tracers move the same way when drift_tracers (W at their own velocity, in
// the massive particles' field at the same stage), else with the inertial circle of their own u.
void drift_with_velocity(System& s, double tau, double f0) {
  DriftVelocity& dv = *s.drift_velocity;
  Particles& p = *s.massive;
  Particles& t = s.tracers->p;
  const bool move_t = s.drift_tracers && t.size() > 0;
  const RotateCoeffs half = rotate_coeffs(0.5 * tau, f0, nullptr, nullptr);
  const RotateCoeffs full = rotate_coeffs(tau, f0, nullptr, nullptr);
  s.drift_wx.resize(p.size());
  s.drift_wy.resize(p.size());
  s.drift_twx.resize(t.size());
  s.drift_twy.resize(t.size());
  // Stage 1: W at the start, then the half-way state (positions moved, velocities turned).
  dv.update(p);
  dv.evaluate(p.x, p.y, p.u, p.v, s.drift_wx, s.drift_wy);
  if (move_t) dv.evaluate(t.x, t.y, t.u, t.v, s.drift_twx, s.drift_twy);
  auto to_half = [&](const Particles& q, Particles& h, const std::vector<double>& wx, const std::vector<double>& wy) {
    h = q;
    for (std::size_t k = 0; k < q.size(); ++k) {
      h.x[k] = q.x[k] + (half.S * wx[k] + half.C * wy[k]);
      h.y[k] = q.y[k] + (-half.C * wx[k] + half.S * wy[k]);
      h.u[k] = half.c * q.u[k] + half.s * q.v[k];
      h.v[k] = -half.s * q.u[k] + half.c * q.v[k];
    }
  };
  to_half(p, s.drift_half_p, s.drift_wx, s.drift_wy);
  if (move_t) to_half(t, s.drift_half_t, s.drift_twx, s.drift_twy);
  // Stage 2: W at the half-way state, turned back by Q(tau/2)^-1, moves the start positions.
  dv.update(s.drift_half_p);
  const Particles& hp = s.drift_half_p;
  dv.evaluate(hp.x, hp.y, hp.u, hp.v, s.drift_wx, s.drift_wy);
  if (move_t) {
    const Particles& ht = s.drift_half_t;
    dv.evaluate(ht.x, ht.y, ht.u, ht.v, s.drift_twx, s.drift_twy);
  }
  auto to_end = [&](Particles& q, const std::vector<double>& wx, const std::vector<double>& wy) {
    for (std::size_t k = 0; k < q.size(); ++k) {
      const double w0x = half.c * wx[k] - half.s * wy[k];  // Q(tau/2)^-1 w
      const double w0y = half.s * wx[k] + half.c * wy[k];
      q.x[k] += full.S * w0x + full.C * w0y;
      q.y[k] += -full.C * w0x + full.S * w0y;
      const double u = q.u[k], v = q.v[k];
      q.u[k] = full.c * u + full.s * v;
      q.v[k] = -full.s * u + full.c * v;
    }
  };
  to_end(p, s.drift_wx, s.drift_wy);
  if (move_t)
    to_end(t, s.drift_twx, s.drift_twy);
  else
    rotate_set(t, tau, f0, nullptr);
  after_move(s);
}

}  // namespace

// Under the tracers_follow_mean_velocity control the tracers drift with the velocity their last
// kick set, X_t <- X_t + tau u_t, and keep it (u-bar is the fluid's velocity field, not an
// inertial particle's: it does not rotate).
void drift_rotate(System& s, double tau) {
  const double f0 = s.controls.explicit_coriolis ? 0.0 : s.phys.f0;
  if (s.drift_velocity) {
    drift_with_velocity(s, tau, f0);
    return;
  }
  const Physics* wrap = s.phys.periodic ? &s.phys : nullptr;
  rotate_set(*s.massive, tau, f0, wrap);
  if (s.mean_velocity) {
    drift_set(s.tracers->p, tau);
    if (s.controls.wrap_tracers && wrap) wrap_set(s.tracers->p, s.phys);
  } else {
    rotate_set(s.tracers->p, tau, f0, s.controls.wrap_tracers ? wrap : nullptr);
  }
  s.positions_changed();  // what after_move does, the wrapping done above
}

void drift(System& s, double tau) {
  if (s.drift_velocity) {  // D(tau): the same midpoint drift without rotation (Q = I)
    drift_with_velocity(s, tau, 0.0);
    return;
  }
  drift_set(*s.massive, tau);
  drift_set(s.tracers->p, tau);
  after_move(s);
}

bool strang_fusable(System& s) { return !s.controls.any() && !s.drift_velocity && s.model->fused() != nullptr; }

void strang_fused(System& s, double dt) {
  FusedSweeps* fs = s.model->fused();
  if (!fs || s.controls.any() || s.drift_velocity)
    throw std::logic_error("strang_fused: needs a model with fused sweeps, no control on and no drift velocity");
  s.evaluate_gradients();
  const double a = 0.5 * dt * s.phys.c0, f0 = s.phys.f0;
  const Physics* wrap = s.phys.periodic ? &s.phys : nullptr;
  Particles& p = *s.massive;
  Particles& t = s.tracers->p;
  // Massive particles, K(dt/2) R(dt): inside the spread of the rebuild, unless a sort is due
  // (ensure_field then sorts between the move and the spread).
  const KickIn km{s.gx.data(), s.gy.data(), a};
  if (!s.sort_due) {
    fs->update_moving(p, kick_rotate_move(p, dt, f0, wrap, km));
    s.positions_changed();
    s.field_current = true;
    ++s.field_updates;
  } else {
    rotate_set(p, dt, f0, wrap, &km);
    s.positions_changed();
    s.ensure_field();
  }
  // Massive particles, the second K(dt/2) inside their gradient sweep.
  fs->gradient_kick(p.x, p.y, s.gx, s.gy, p.u, p.v, a);
  // Tracers: K(dt/2) R(dt) range by range inside the gather of their second K(dt/2).
  if (t.size() > 0) {
    const FusedSweeps::MoveRange move = kick_rotate_move(t, dt, f0, nullptr, KickIn{s.tgx.data(), s.tgy.data(), a});
    fs->gradient_kick(t.x, t.y, s.tgx, s.tgy, t.u, t.v, a, &move);
  }
  s.gradients_current = true;
}

namespace {

// Strang splitting K(dt/2) R(dt) K(dt/2): symplectic, symmetric, second order (docs/method.md
// section 3). strang_fused when its preconditions hold: the same values, fewer sweeps.
void step_strang(System& s, double dt) {
  if (strang_fusable(s)) {
    strang_fused(s, dt);
    return;
  }
  kick(s, 0.5 * dt);
  drift_rotate(s, dt);
  kick(s, 0.5 * dt);
}

// Generalised Stormer-Verlet for the rotating frame (docs/method.md section 3): the Coriolis
// term implicit (backward Euler) in the first half kick, explicit in the second, the drift
// between:
//   u_{1/2}  = u_n - (dt/2) (c0 grad hbar(X_n) + f0 J u_{1/2})      ((I + bJ) u_{1/2} = u_n - a g_n)
//   X_{n+1}  = X_n + dt u_{1/2}
//   u_{n+1}  = u_{1/2} - (dt/2) (c0 grad hbar(X_{n+1}) + f0 J u_{1/2})
// with a = c0 dt/2, b = f0 dt/2. As maps, step = K(dt/2) E D(dt) B K(dt/2) with B = (I + bJ)^-1
// and E = I - bJ on u: the kicks are symplectic for the two-form
// sum_k m_k (dX_k ^ du_k - f0 dx_k ^ dy_k) and so is E D B (a short computation with
// C = (I + bJ)^-1: D^T W D = W), hence the step, and it conserves circulation like Strang.
// It is also reversible: with u and f0 reversed, B and E trade places and each map inverts.
void step_verlet(System& s, double dt) {
  kick_coriolis(s, 0.5 * dt, CoriolisKick::backward);
  drift(s, dt);
  kick_coriolis(s, 0.5 * dt, CoriolisKick::forward);
}

// NEGATIVE CONTROL (docs/method.md section 3): Stormer-Verlet with the Coriolis term by the
// implicit midpoint rule in both half kicks, K_mid(dt/2) D(dt) K_mid(dt/2). Reversible and
// second order, but not symplectic for the rotating-frame two-form: its circulation defect is
// O(dt^2), which no loop resolution M removes.
void step_verlet_midpoint(System& s, double dt) {
  kick_coriolis(s, 0.5 * dt, CoriolisKick::midpoint);
  drift(s, dt);
  kick_coriolis(s, 0.5 * dt, CoriolisKick::midpoint);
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
  auto fill = [&](const Particles& q, const std::vector<double>& gx, const std::vector<double>& gy, Particles& k) {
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
  if (s.drift_velocity) throw std::logic_error("rk4: no drift velocity (XSPH) in its right-hand side");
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
  Particles& Yp = s.stage_p;
  Particles& Yt = s.stage_t;
  Particles& Kp = s.stage_k1;
  Particles& Kt = s.stage_t1;
  Particles& Ap = s.stage_k2;
  Particles& At = s.stage_t2;
  auto zero = [](Particles& a) {
    std::fill(a.x.begin(), a.x.end(), 0.0);
    std::fill(a.y.begin(), a.y.end(), 0.0);
    std::fill(a.u.begin(), a.u.end(), 0.0);
    std::fill(a.v.begin(), a.v.end(), 0.0);
  };
  zero(Ap);
  zero(At);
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

constexpr std::array<IntegratorInfo, 5> kRegistry = {{
    {"strang", 2, true, true, false, 1,
     "Strang splitting K(dt/2) R(dt) K(dt/2) with the exact inertial-circle flow R (default)", step_strang},
    {"verlet", 2, true, true, false, 1,
     "generalised Stormer-Verlet K(dt/2) D(dt) K(dt/2), Coriolis implicit in the first half kick, "
     "explicit in the second",
     step_verlet},
    {"verlet_midpoint_coriolis", 2, false, true, true, 1,
     "DELIBERATELY WRONG for circulation (docs/method.md section 3): Stormer-Verlet with Coriolis by the "
     "implicit midpoint rule in both half kicks, not symplectic, O(dt^2) circulation defect; a negative control",
     step_verlet_midpoint},
    {"yoshida", 4, true, true, false, 3, "Yoshida's symmetric triple jump of the Strang step", step_yoshida},
    {"rk4", 4, false, false, false, 4, "classical Runge-Kutta 4 on the full ODE: the non-symplectic contrast",
     step_rk4},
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
