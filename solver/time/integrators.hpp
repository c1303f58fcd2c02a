#pragma once
// Time stepping (docs/method.md section 3, paper section 3): the exactly solvable sub-flows
// and their compositions, kept as a registry of data {name, order, symplectic, ...} that tests
// loop over.
//
//   kick K(tau):          X fixed, u <- u - tau c0 grad hbar(X)        (hbar frozen: X is)
//   drift-rotate R(tau):  exact flow of dX/dt = u, du/dt = -f0 J u:
//                         u <- Q u, X <- X + (I - Q) J^-1 u_old / f0,  Q = rotation by -f0 tau
//   drift D(tau):         X <- X + tau u                               (Verlet)
//
// Both K and R move massive particles and tracers alike (tracers in the field of the massive
// particles only). Each conserves the circulation of the absolute velocity u + (f0/2) J X
// around every closed material loop, so compositions of them do too. The Strang step is
// K(dt/2) R(dt) K(dt/2), written as those three calls (step_strang); strang_fused below is the
// one optimisation of it, with the same values.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include "solver/core/config.hpp"
#include "solver/core/model.hpp"
#include "solver/core/particles.hpp"
#include "solver/core/physics.hpp"

namespace kelvin {

class MeanVelocity;  // pv.hpp

// The velocity the positions move with in R and D, when it is not the particles' own u: the
// model's choice (XSPH, solver/sph/xsph.hpp: (1 - eps) u_k + eps u-bar(X_k), docs/method.md
// section 2.1). The velocities u still obey du/dt = -c0 grad hbar - f0 J u. Two phases, like
// MeanVelocity: update() takes the massive particles' positions and velocities, evaluate() gives
// the drift velocity w at points with their own velocities (u, v).
class DriftVelocity {
 public:
  virtual ~DriftVelocity() = default;
  virtual void update(const Particles& massive) = 0;
  virtual void evaluate(std::span<const double> x, std::span<const double> y, std::span<const double> u,
                        std::span<const double> v, std::span<double> wx, std::span<double> wy) = 0;
};

// Everything a step acts on. The field of `model` is kept in step with the massive particles'
// positions: a drift marks it stale and the next kick rebuilds it, so the Strang step spreads
// once per step (the field after R is reused by the next step's first half kick).
struct System {
  Physics phys;  // a copy: reversibility tests flip the sign of f0
  Model* model = nullptr;
  Particles* massive = nullptr;
  Tracers* tracers = nullptr;
  Controls controls;
  bool field_current = false;
  bool gradients_current = false;  // gx.. hold grad hbar at the current positions
  long field_updates = 0;          // counts model field rebuilds (cost accounting, tests)
  // Sorting for locality: every sort_every steps (0: never) before_step() marks a sort due, and
  // the next field rebuild of the step (when the positions have moved, so no cached field or
  // gradient refers to the old order) first reorders the massive particles by
  // Model::locality_order. The schedule depends only on the step number: a restart sorts where
  // the uninterrupted run did.
  long sort_every = 0;
  bool sort_due = false;
  long sorts = 0;  // sorts done (tests)
  void before_step(long step) {
    if (sort_every > 0 && (step - 1) % sort_every == 0) sort_due = true;
  }
  // Reorders the massive particles now (x, y, u, v, m and id; RK4's stage copies are dropped),
  // if the model has an order; marks the field stale.
  void sort_for_locality();

  System(const Physics& ph, Model& mdl, Particles& p, Tracers& t, const Controls& c = {});
  void ensure_field();  // rebuild the field if the massive particles moved
  // grad hbar at the massive particles and tracers into the scratch arrays below. Kicks do not
  // move anything, so the gradients of a step's last half kick serve the next step's first.
  void evaluate_gradients();
  // Call after moving particles or tracers by hand (the sub-flows call it themselves).
  void positions_changed() { field_current = gradients_current = false; }

  // The tracers_follow_mean_velocity control's field u-bar (eq. 3.4) on the model's grid; null
  // without the control.
  std::shared_ptr<MeanVelocity> mean_velocity;

  // Null: positions drift with their own velocity u (every scheme of docs/method.md section 3).
  // Set: R and D move the massive particles, and the tracers when drift_tracers, with this
  // velocity instead, by the midpoint rule of drift_rotate (integrators.cpp); not used by RK4
  // or the fused Strang step.
  DriftVelocity* drift_velocity = nullptr;
  bool drift_tracers = true;

  // scratch, sized once
  std::vector<double> gx, gy, tgx, tgy;
  Particles drift_half_p, drift_half_t;  // the midpoint state of a drift with drift_velocity
  std::vector<double> drift_wx, drift_wy, drift_twx, drift_twy;
  std::vector<std::uint32_t> order;
  std::vector<double> permute_scratch;
  std::vector<std::uint64_t> id_scratch;
  Particles stage_p, stage_k1, stage_k2;  // RK4 only
  Particles stage_t, stage_t1, stage_t2;
};

// The sub-flows (public for tests and for composing new schemes). Under the explicit_coriolis
// control every kick takes the Coriolis term by forward Euler and R is a pure drift.
void kick(System& s, double tau);          // K(tau)
void drift_rotate(System& s, double tau);  // R(tau)
void drift(System& s, double tau);         // D(tau)
// Kicks with the Coriolis term inside, for Verlet: u' = u - tau (c0 grad hbar(X) + f0 J u*),
//   forward:  u* = u         u' = (I - b J) u - a g               (b = tau f0, a = tau c0)
//   backward: u* = u'        u' = (I + b J)^-1 (u - a g)
//   midpoint: u* = (u + u')/2   u' = (I + b J / 2)^-1 ((I - b J / 2) u - a g)
enum class CoriolisKick { forward, backward, midpoint };
void kick_coriolis(System& s, double tau, CoriolisKick how);

// The Strang step K(dt/2) R(dt) K(dt/2) with the sweeps fused (FusedSweeps, model.hpp): the
// massive particles' kick and rotation ride along the spread of the field rebuild (unless a
// sort is due, which must come between them), their second kick along the gradient sweep, and
// the tracers' first kick and rotation along the gather of their second kick (tracers do not
// enter the field, so their move can wait). The same values as kick(dt/2); drift_rotate(dt);
// kick(dt/2), bitwise (tests/test_integrators.cpp), on any thread count. Preconditions
// (strang_fusable): no control on, and a model with fused sweeps; std::logic_error otherwise.
bool strang_fusable(System& s);
void strang_fused(System& s, double dt);

struct IntegratorInfo {
  std::string_view name;
  int order;        // classical order of the one-step map
  bool symplectic;  // preserves the rotating-frame symplectic form (tested)
  bool reversible;  // step(dt) with u and f0 reversed inverts step(dt) (tested)
  bool control;     // a deliberately wrong scheme kept as a negative control
  int field_updates_per_step;
  std::string_view description;
  void (*step)(System&, double dt);
};

std::span<const IntegratorInfo> integrator_registry();
// Throws std::invalid_argument naming the known integrators if `name` is not one of them.
const IntegratorInfo& find_integrator(std::string_view name);

}  // namespace kelvin
