// The run loop: case -> initial state -> integrator steps -> diagnostics at output times.
#include "solver/run.hpp"

#include <chrono>
#include <optional>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "solver/diagnostics.hpp"
#include "solver/hpm/hpm_model.hpp"
#include "solver/initial.hpp"
#include "solver/integrators.hpp"
#include "solver/interrupt.hpp"
#include "solver/loops.hpp"
#include "solver/sph/sph_model.hpp"

namespace kelvin {

std::unique_ptr<Model> make_model(const RunConfig& cfg) {
  if (cfg.method == MethodKind::hpm)
    return std::make_unique<HpmModel>(cfg.physics, cfg.hpm, cfg.controls.grid_gradient_force);
  return std::make_unique<SphModel>(cfg.physics, cfg.sph, cfg.physics.L / cfg.n_side);
}

namespace {

void sample_loops(const RunConfig& cfg, const Tracers& tr, double t, double res_len,
                  const std::vector<std::vector<double>>* c0, RunRecord& rec,
                  std::vector<std::vector<double>>* c0_out) {
  for (std::size_t r = 0; r < tr.rings.size(); ++r) {
    const Ring& ring = tr.rings[r];
    if (c0_out) c0_out->emplace_back();
    for (std::size_t j = 0; j < ring.sample_M.size(); ++j) {
      const std::size_t M = ring.sample_M[j];
      const double C = circulation(tr, ring, M, cfg.physics.f0,
                                   !cfg.controls.circulation_without_rotation);
      if (c0_out) (*c0_out)[r].push_back(C);
      const double Cref = c0 ? (*c0)[r][j] : C;
      rec.circulation.push_back({t, r, M, C, (C - Cref) / Cref});
      const LoopGeometry g = loop_geometry(tr, ring, M);
      rec.loops.push_back({t, r, M, g.length, g.area, g.max_turning, g.max_segment / res_len});
    }
  }
}

}  // namespace

RunRecord run_case(const RunConfig& cfg, const ProgressFn& progress) {
  RunRecord rec;
  rec.config = cfg;
  const Physics& ph = cfg.physics;
  const IntegratorInfo& integ = find_integrator(cfg.integrator);

  auto model = make_model(cfg);
  Particles p = make_lattice(cfg);
  Tracers tr = make_tracers(cfg.rings);
  set_initial_velocities(cfg, *model, p, tr.p);
  System sys(ph, *model, p, tr, cfg.controls);
  sys.ensure_field();
  rec.resolution_length = model->resolution_length();
  rec.n_particles = p.size();
  rec.n_tracers = tr.size();

  // Output steps: each output time is a whole number of steps (checked by validation).
  std::vector<long> out_steps;
  for (double t : cfg.output_times) out_steps.push_back(std::lround(t / cfg.dt));
  const long n_steps = out_steps.empty() ? 0 : out_steps.back();

  const Conserved q0 = conserved_quantities(ph, *model, p);
  // Free space has no rest state at a mean depth: there errors are relative to H(0) itself.
  rec.available_energy = ph.periodic ? available_energy(ph, q0.energy, q0.mass) : q0.energy;
  auto diag_row = [&](double t) {
    sys.ensure_field();
    const Conserved q = conserved_quantities(ph, *model, p);
    DiagRow d{t, q.mass, q.kinetic, q.potential, q.energy,
              (q.energy - q0.energy) / rec.available_energy, q.px, q.py, q.angular};
    if (!std::isfinite(q.energy)) {
      std::ostringstream os;
      os << "the state became non-finite (energy " << q.energy << ")";
      throw std::runtime_error(os.str());
    }
    rec.max_energy_rel_error = std::max(rec.max_energy_rel_error, std::abs(d.energy_rel_error));
    rec.diagnostics.push_back(d);
  };
  diag_row(0.0);
  std::vector<std::vector<double>> C0;
  sample_loops(cfg, tr, 0.0, rec.resolution_length, nullptr, rec, &C0);
  // Snapshots reuse the PV machinery on their own (finer) plotting grid.
  std::optional<PvDiagnostics> snap;
  if (!cfg.snapshot_times.empty()) snap.emplace(ph, cfg.snapshot_grid, p, tr, false);
  auto take_snapshot = [&](double t) {
    for (double ts : cfg.snapshot_times)
      if (std::abs(ts - t) <= 1e-9 * std::max(1.0, t)) {
        PvSample unused;
        snap->sample(t, p, tr, unused);
        Snapshot s;
        s.t = t;
        s.revolutions = ph.f0 != 0 ? t / ph.revolution_period() : NAN;
        s.n = snap->n();
        s.x0 = ph.x0;
        s.y0 = ph.y0;
        s.L = ph.L;
        s.h = snap->grid_depth();
        s.u = snap->grid_u();
        s.v = snap->grid_v();
        s.zeta = snap->vorticity();
        s.q = snap->grid_pv();
        s.particles = p;
        s.particle_q = snap->particle_pv();
        s.tracers = tr;
        rec.snapshots.push_back(std::move(s));
      }
  };
  std::optional<PvDiagnostics> pv;
  if (cfg.pv && ph.periodic) {  // the PV grid is periodic (spectral curl); none in free space
    pv.emplace(ph, cfg.pv_grid_resolved(), p, tr);
    rec.pv.push_back(pv->sample(0.0, p, tr));
  }

  const auto start = std::chrono::steady_clock::now();
  std::size_t next_out = 0;
  long step = 1;
  try {
    for (; step <= n_steps; ++step) {
      if (interrupt_requested()) {
        rec.signal = interrupt_signal();
        std::ostringstream os;
        os << "interrupted by signal " << rec.signal << " before step " << step << " (t = " << (step - 1) * cfg.dt
           << ")";
        rec.failure = os.str();
        break;
      }
      integ.step(sys, cfg.dt);
      const double t = static_cast<double>(step) * cfg.dt;
      const bool is_out = next_out < out_steps.size() && step == out_steps[next_out];
      if (step % cfg.diagnostics_every == 0 || is_out) diag_row(t);
      if (is_out) {
        sample_loops(cfg, tr, t, rec.resolution_length, &C0, rec, nullptr);
        if (pv) rec.pv.push_back(pv->sample(t, p, tr));
        if (snap) take_snapshot(t);
        ++next_out;
      }
      if (progress) progress(step, n_steps, t);
    }
  } catch (const std::exception& e) {
    // A numerical fault: keep what was recorded up to the last good step.
    std::ostringstream os;
    os << "numerical fault at step " << step << " (t = " << step * cfg.dt << "): " << e.what();
    rec.failure = os.str();
  }
  rec.complete = rec.failure.empty();
  rec.steps = rec.complete ? n_steps : step - 1;
  rec.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  rec.steps_per_second = rec.wall_seconds > 0 ? rec.steps / rec.wall_seconds : 0.0;
  return rec;
}

}  // namespace kelvin
