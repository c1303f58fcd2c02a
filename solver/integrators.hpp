#pragma once
// Time stepping (METHOD 3, paper section 3): the two exactly solvable sub-flows and their
// compositions, kept as a registry of data {name, order, symplectic, ...} that tests loop over.
//
//   kick K(tau):          X fixed, u <- u - tau c0 grad hbar(X)        (hbar frozen: X is)
//   drift-rotate R(tau):  exact flow of dX/dt = u, du/dt = -f0 J u:
//                         u <- Q u, X <- X + (I - Q) J^-1 u_old / f0,  Q = rotation by -f0 tau
//
// Both maps move massive particles and tracers alike (tracers in the field of the massive
// particles only). Each conserves the circulation of the absolute velocity u + (f0/2) J X
// around every closed material loop, so compositions of them do too.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "solver/config.hpp"
#include "solver/model.hpp"
#include "solver/particles.hpp"
#include "solver/physics.hpp"

namespace kelvin {

// Everything a step acts on. The field of `model` is kept in step with the massive particles'
// positions: a drift marks it stale and the next kick rebuilds it, so the Strang step spreads
// once per step (the field after R is reused by the next step's first half kick).
struct System {
  Physics phys;          // a copy: reversibility tests flip the sign of f0
  Model* model = nullptr;
  Particles* massive = nullptr;
  Tracers* tracers = nullptr;
  Controls controls;
  bool field_current = false;
  bool gradients_current = false;  // gx.. hold grad hbar at the current positions
  long field_updates = 0;  // counts model->update calls (cost accounting, tests)
  // Sorting for locality (issue 5): every sort_every steps (0: never) before_step() marks a sort
  // due, and the next field rebuild of the step (when the positions have moved, so no cached
  // field or gradient refers to the old order) first reorders the massive particles by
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
  void ensure_field();     // rebuild the field if the massive particles moved
  // grad hbar at the massive particles and tracers into the scratch arrays below. Kicks do not
  // move anything, so the gradients of a step's last half kick serve the next step's first.
  void evaluate_gradients();
  // Call after moving particles or tracers by hand (the sub-flows call it themselves).
  void positions_changed() { field_current = gradients_current = false; }

  // scratch, sized once
  std::vector<double> gx, gy, tgx, tgy;
  std::vector<std::uint32_t> order;
  std::vector<double> permute_scratch;
  std::vector<std::uint64_t> id_scratch;
  Particles stage_p, stage_k1, stage_k2;  // RK4 only
  Particles stage_t, stage_t1, stage_t2;
};

// The sub-flows (public for tests and for composing new schemes).
void kick(System& s, double tau);                 // K(tau); explicit Coriolis under the control
void drift_rotate(System& s, double tau);         // R(tau); a pure drift under explicit_coriolis
void drift(System& s, double tau);                // X <- X + tau u (Verlet)
// K(tau_kick) then R(tau) in one sweep: the same values as kick() then drift_rotate(), without
// the explicit-Coriolis control (the Strang step uses it when that control is off). When the
// model can (Model::update_moving, HPM) and no sort is due, the massive particles' sweep also
// rebuilds the field on the way: the values of ensure_field() afterwards.
void kick_rotate(System& s, double tau_kick, double tau);
// K(tau_kick) R(tau) K(tau_kick) (the Strang step without the explicit-Coriolis control): the
// values of kick_rotate() then kick(). The tracers' first kick and rotation ride along their
// gather in the second kick when the model can fuse them (Model::gradient_kick with a move).
void kick_rotate_kick(System& s, double tau_kick, double tau);
void kick_implicit_coriolis(System& s, double tau);  // u' = u - tau (c0 grad hbar + f0 J (u + u')/2)

struct IntegratorInfo {
  std::string_view name;
  int order;                 // classical order of the one-step map
  bool symplectic;           // preserves the rotating-frame symplectic form (tested)
  bool reversible;           // symmetric: step(-dt) inverts step(dt) (tested)
  int field_updates_per_step;
  std::string_view description;
  void (*step)(System&, double dt);
};

std::span<const IntegratorInfo> integrator_registry();
// Throws std::invalid_argument naming the known integrators if `name` is not one of them.
const IntegratorInfo& find_integrator(std::string_view name);

}  // namespace kelvin
