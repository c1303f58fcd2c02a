#pragma once
// Small helpers shared by the test suites: build a live simulation from a RunConfig in memory.
#include <memory>

#include "solver/core/config.hpp"
#include "solver/diagnostics/diagnostics.hpp"
#include "solver/initial/initial.hpp"
#include "solver/time/integrators.hpp"
#include "solver/loops/loops.hpp"
#include "solver/run/run.hpp"

namespace kelvin::testing {

struct Sim {
  RunConfig cfg;
  std::unique_ptr<Model> model;
  Particles p;
  Tracers tr;
  std::unique_ptr<System> sys;

  Sim(const Sim&) = delete;  // sys points into this object
  Sim& operator=(const Sim&) = delete;
  explicit Sim(const RunConfig& c) : cfg(c) {
    model = make_model(cfg);
    p = make_lattice(cfg);
    tr = make_tracers(cfg.rings);
    set_initial_velocities(cfg, *model, p, tr.p);
    sys = std::make_unique<System>(cfg.physics, *model, p, tr, cfg.controls);
  }
  void steps(const IntegratorInfo& it, double dt, long n) {
    for (long i = 0; i < n; ++i) it.step(*sys, dt);
  }
  Conserved conserved() {
    sys->ensure_field();
    return conserved_quantities(sys->phys, *model, p);
  }
};

// The reference case of docs/method.md section 6 at reduced size: n_side^2 particles on a grid^2 HPM grid.
inline RunConfig small_two_vortex(int n_side = 64, int grid = 16) {
  RunConfig c;
  c.n_side = n_side;
  c.hpm.grid = grid;
  RingSpec r;
  r.M = 64;
  r.sample_M = {64};
  c.rings = {r};
  return c;
}

// The same case run by SPH (its default kernel) at dt = 0.0025, the SPH studies' step.
inline RunConfig small_sph_two_vortex(int n_side = 64) {
  RunConfig c = small_two_vortex(n_side, 16);
  c.method = MethodKind::sph;
  c.dt = 0.0025;
  return c;
}

}  // namespace kelvin::testing
