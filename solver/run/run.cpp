// The run loop: case -> initial state -> integrator steps -> diagnostics at output times.
#include "solver/run/run.hpp"

#include <chrono>
#include <cstring>
#include <optional>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "solver/diagnostics/diagnostics.hpp"
#include "solver/hpm/hpm_model.hpp"
#include "solver/initial/initial.hpp"
#include "solver/time/integrators.hpp"
#include "solver/loops/loops.hpp"
#include "solver/loops/patch.hpp"
#include "solver/sph/sph_model.hpp"
#include "solver/sph/xsph.hpp"

namespace kelvin {

std::unique_ptr<Model> make_model(const RunConfig& cfg) {
  if (cfg.method == MethodKind::hpm) return std::make_unique<HpmModel>(cfg.physics, cfg.hpm, cfg.controls);
  return std::make_unique<SphModel>(cfg.physics, cfg.sph, cfg.physics.L / cfg.n_side);
}

namespace {

// A checkpoint callback's failure, told apart from a numerical fault.
struct CheckpointFailure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Circulation and geometry rows of every loop at time t, every quadrature (loops.hpp). At t = 0
// (c0 null) C_M(0) per quadrature, c0[r][j kQuadratureCount + q], and whether relative errors
// against it are defined (pv.hpp circulation_defined, judged on the central sum) go to c0_out and
// defined_out; later e_M = (C_M - C_M(0)) / C_M(0), NaN for a loop whose C_M(0) is not defined.
// `ctr` carries the velocities the circulation integrates (tr itself, or under XSPH with
// sph.xsph_loop = "drift" the tracers' drift velocities); the geometry is tr's.
void sample_loops(const RunConfig& cfg, const Tracers& tr, const Tracers& ctr, double t, double res_len,
                  const std::vector<std::vector<double>>* c0, const std::vector<std::vector<bool>>& defined,
                  RunRecord& rec, std::vector<std::vector<double>>* c0_out,
                  std::vector<std::vector<bool>>* defined_out) {
  const bool rot = !cfg.controls.circulation_without_rotation;
  for (std::size_t r = 0; r < tr.rings.size(); ++r) {
    const Ring& ring = tr.rings[r];
    if (c0_out) c0_out->emplace_back();
    if (defined_out) defined_out->emplace_back();
    for (std::size_t j = 0; j < ring.sample_M.size(); ++j) {
      const std::size_t M = ring.sample_M[j];
      CirculationRow row;
      row.t = t;
      row.ring = r;
      row.M = M;
      bool ok = true;
      for (Quadrature q : kQuadratures) {
        const auto k = static_cast<std::size_t>(q);
        const CirculationSum cs = circulation_sum(ctr, ring, M, cfg.physics, q, rot);
        if (q == Quadrature::central) {
          ok = defined_out ? circulation_defined(cs.value, cs.abs_sum) : bool(defined[r][j]);
          if (defined_out) (*defined_out)[r].push_back(ok);
        }
        if (c0_out) (*c0_out)[r].push_back(cs.value);
        const double Cref = c0 ? (*c0)[r][j * kQuadratureCount + k] : cs.value;
        const CirculationRow::Value v{cs.value, ok ? (cs.value - Cref) / Cref : NAN, cs.abs_sum};
        if (q == Quadrature::central)
          row.circulation = v.circulation, row.rel_error = v.rel_error, row.abs_sum = v.abs_sum;
        else
          row.other[k - 1] = v;
      }
      rec.circulation.push_back(row);
      const LoopGeometry g = loop_geometry(tr, ring, M);
      rec.loops.push_back({t, r, M, g.length, g.area, g.max_turning, g.max_segment / res_len});
    }
  }
}

}  // namespace

RunRecord run_case(const RunConfig& cfg, const ProgressFn& progress) {
  RunOptions o;
  o.progress = progress;
  return run_case(cfg, o);
}

namespace {

// Artificial viscosity (sph.viscosity_alpha, beta; SphModel::viscous_acceleration) is not a
// Hamiltonian vector field, so it is split off the integrator's step Phi(dt):
//   V(dt/2) Phi(dt) V(dt/2),   V(tau): u <- u + tau a(X, u), positions frozen,
// V taken by forward Euler for the massive particles and the tracers alike, with every depth and
// velocity read before any is changed. The splitting is symmetric but V is first order: the
// viscous part is first order in dt. Without viscosity the step is Phi(dt) unchanged.
void viscous_kick(const RunConfig& cfg, System& sys, const SphModel& model, double tau) {
  sys.ensure_field();
  Particles& p = *sys.massive;
  Particles& t = sys.tracers->p;
  std::vector<double> hm(p.size()), ax(p.size()), ay(p.size());
  model.depth(p.x, p.y, hm);
  std::vector<double> ht(t.size()), tx(t.size()), ty(t.size());
  if (t.size() > 0) {
    model.depth(t.x, t.y, ht);
    model.viscous_acceleration(cfg.sph.viscosity_alpha, cfg.sph.viscosity_beta, p.u, p.v, hm, t.x, t.y, t.u, t.v, ht,
                               tx, ty);
  }
  model.viscous_acceleration(cfg.sph.viscosity_alpha, cfg.sph.viscosity_beta, p.u, p.v, hm, p.x, p.y, p.u, p.v, hm, ax,
                             ay);
  for (std::size_t k = 0; k < p.size(); ++k) {
    p.u[k] += tau * ax[k];
    p.v[k] += tau * ay[k];
  }
  for (std::size_t k = 0; k < t.size(); ++k) {
    t.u[k] += tau * tx[k];
    t.v[k] += tau * ty[k];
  }
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

// A restart state against the one rebuilt at t = 0 from the configuration: same sizes, same
// quantities fixed at t = 0 (bit for bit), a step inside the run.
void check_resume(const RunState& r, const RunState& fresh, long n_steps) {
  auto fail = [](const std::string& what) {
    throw RestartMismatch("cannot restart: " + what +
                          " (the checkpoint does not belong to this configuration and binary)");
  };
  if (r.step < 0 || r.step > n_steps)
    fail("the checkpoint is at step " + std::to_string(r.step) + ", outside the run's 0.." + std::to_string(n_steps));
  const Particles &p = r.massive, &t = r.tracers.p;
  const std::size_t n = fresh.massive.size(), nt = fresh.tracers.size();
  if (p.x.size() != n || p.y.size() != n || p.u.size() != n || p.v.size() != n || p.m.size() != n)
    fail("the checkpoint holds " + std::to_string(p.x.size()) + " particles, the case " + std::to_string(n));
  if (t.x.size() != nt || t.y.size() != nt || t.u.size() != nt || t.v.size() != nt)
    fail("the checkpoint holds " + std::to_string(t.x.size()) + " tracers, the case " + std::to_string(nt));
  // The stored particles are in the order of the sorts done (id: their lattice indices).
  if (!p.id.empty()) {
    if (p.id.size() != n)
      fail("the particle order holds " + std::to_string(p.id.size()) + " entries, not " + std::to_string(n));
    std::vector<bool> seen(n, false);
    for (std::uint64_t l : p.id) {
      if (l >= n || seen[l]) fail("the particle order is not a permutation of the lattice");
      seen[l] = true;
    }
  }
  for (std::size_t k = 0; k < n; ++k)
    if (!same_bits(p.m[k], fresh.massive.m[p.id.empty() ? k : p.id[k]])) fail("the particle masses differ");
  if (!same_bits(r.energy0, fresh.energy0)) fail("H(0) differs");
  if (!same_bits(r.mass0, fresh.mass0)) fail("the mass at t = 0 differs");
  if (r.circulation0.size() != fresh.circulation0.size()) fail("the number of rings differs");
  for (std::size_t k = 0; k < r.circulation0.size(); ++k)
    if (!same_bits(r.circulation0[k], fresh.circulation0[k])) fail("C_M(0) of ring " + std::to_string(k) + " differs");
  if (!same_bits(r.pv_q0, fresh.pv_q0)) fail("the initial PV q_k(0) differs");
  if (!same_bits(r.snapshot_q0, fresh.snapshot_q0)) fail("the initial PV of the snapshot grid differs");
}

}  // namespace

RunRecord run_case(const RunConfig& cfg, const RunOptions& opts) {
  RunState st;
  RunRecord& rec = st.record;
  rec.config = cfg;
  const Physics& ph = cfg.physics;
  const IntegratorInfo& integ = find_integrator(cfg.integrator);

  auto model = make_model(cfg);
  const SphModel* viscous =
      cfg.method == MethodKind::sph && cfg.sph.viscous() ? dynamic_cast<const SphModel*>(model.get()) : nullptr;
  Particles& p = st.massive;
  Tracers& tr = st.tracers;
  p = make_lattice(cfg);
  tr = make_tracers(cfg.rings);
  std::optional<PatchLattice> patch;  // after the rings' tracers, moved with them
  if (cfg.patch.cells > 0) patch = append_patch(tr, cfg.patch);
  set_initial_velocities(cfg, *model, p, tr.p);
  System sys(ph, *model, p, tr, cfg.controls);
  sys.sort_every = cfg.method == MethodKind::hpm ? cfg.hpm.sort_every : 0;
  // XSPH (solver/sph/xsph.hpp): the drift velocity of R and D; none when eps = 0 (plain SPH).
  std::optional<XsphDrift> xsph;
  if (cfg.method == MethodKind::sph && cfg.sph.xsph_eps != 0.0) {
    xsph.emplace(ph, cfg.sph, ph.L / cfg.n_side, cfg.sph.xsph_eps);
    sys.drift_velocity = &*xsph;
    sys.drift_tracers = cfg.sph.xsph_loop != XsphLoop::interpolated;
  }
  // The tracers whose velocities the loop circulation integrates: under XSPH with xsph_loop =
  // "drift" a copy carrying w = (1 - eps) u + eps u-bar(X) of the current state, else tr itself.
  Tracers drift_tracers;
  auto loop_tracers = [&]() -> const Tracers& {
    if (!xsph || cfg.sph.xsph_loop != XsphLoop::drift) return tr;
    drift_tracers = tr;
    xsph->update(p);
    xsph->evaluate(tr.p.x, tr.p.y, tr.p.u, tr.p.v, drift_tracers.p.u, drift_tracers.p.v);
    return drift_tracers;
  };
  sys.ensure_field();
  rec.resolution_length = model->resolution_length();
  rec.n_particles = p.size();
  rec.n_tracers = tr.size();

  // Output steps: each output time is a whole number of steps (checked by validation; checked
  // here too for callers that skip it, so that lround never sees a non-finite or huge ratio).
  std::vector<long> out_steps;
  for (double t : cfg.output_times) {
    const double steps = t / cfg.dt;
    if (!(cfg.dt > 0) || !(steps >= 0 && steps <= 1e15))
      throw std::invalid_argument("time.dt = " + std::to_string(cfg.dt) + " and the output time " + std::to_string(t) +
                                  " do not make a whole number of steps between 0 and 1e15");
    out_steps.push_back(std::lround(steps));
  }
  const long n_steps = out_steps.empty() ? 0 : out_steps.back();

  const Conserved q0 = conserved_quantities(ph, *model, p);
  if (!std::isfinite(q0.energy) || !std::isfinite(q0.mass)) {
    // Before any step: the inputs themselves leave double precision (e.g. physics.L = 1e200
    // squares to overflow), not the integration.
    std::ostringstream os;
    os << "the initial state's energy H(0) = " << q0.energy << " (mass " << q0.mass
       << ") is not finite: domain.L = " << ph.L << ", physics.f0 = " << ph.f0 << ", physics.c0 = " << ph.c0
       << ", physics.H = " << ph.H << " and the initial condition's amplitude (" << initial_depth_key(cfg)
       << ") overflow double precision; use values nearer 1 (docs/method.md section 5)";
    throw InitialStateError(os.str());
  }
  st.energy0 = q0.energy;
  st.mass0 = q0.mass;
  // The energy above that of the resting lattice (diagnostics.hpp). Free space has no rest state
  // at a mean depth: there errors are relative to H(0) itself.
  rec.available_energy = ph.periodic ? available_energy(*make_model(cfg), p, q0.energy) : q0.energy;
  auto diag_row = [&](double t) {
    sys.ensure_field();
    const Conserved q = conserved_quantities(ph, *model, p);
    DiagRow d{t,    q.mass, q.kinetic, q.potential, q.energy, (q.energy - q0.energy) / rec.available_energy,
              q.px, q.py,   q.angular};
    if (!std::isfinite(q.energy)) {
      std::ostringstream os;
      os << "the state became non-finite (energy " << q.energy << ")";
      throw std::runtime_error(os.str());
    }
    rec.max_energy_rel_error = std::max(rec.max_energy_rel_error, std::abs(d.energy_rel_error));
    d.energy_abs_max = rec.max_energy_rel_error;
    rec.diagnostics.push_back(d);
  };
  // Between rows: only the running maximum of |H - H(0)| / available, so that the largest
  // energy error is the every-step maximum whatever diagnostics_every is.
  auto track_energy = [&]() {
    sys.ensure_field();
    const Conserved q = conserved_quantities(ph, *model, p);
    rec.max_energy_rel_error =
        std::max(rec.max_energy_rel_error, std::abs((q.energy - q0.energy) / rec.available_energy));
  };
  diag_row(0.0);
  // Particle-noise energy at output times, on the method's own grid (HPM only, see run.hpp).
  std::optional<MeanVelocity> ubar;
  if (cfg.method == MethodKind::hpm && ph.periodic) ubar.emplace(ph, cfg.hpm.grid);
  // SPH: the same with its own kernel u-bar, kept apart in sph_noise (run.hpp).
  const auto* sph_model = cfg.method == MethodKind::sph ? dynamic_cast<const SphModel*>(model.get()) : nullptr;
  auto noise_row = [&](double t) {
    if (ubar) rec.noise.push_back({t, particle_noise_energy(p, *ubar), rec.diagnostics.back().kinetic});
    if (sph_model) {
      sys.ensure_field();
      rec.sph_noise.push_back({t, sph_particle_noise_energy(p, *sph_model), rec.diagnostics.back().kinetic});
    }
  };
  noise_row(0.0);
  std::vector<std::vector<double>>& C0 = st.circulation0;
  std::vector<std::vector<bool>> C0_defined;  // from the t = 0 state, also on restart
  sample_loops(cfg, tr, loop_tracers(), 0.0, rec.resolution_length, nullptr, C0_defined, rec, &C0, &C0_defined);
  // Snapshots reuse the PV machinery on their own (finer) plotting grid.
  std::optional<PvDiagnostics> snap;
  if (!cfg.snapshot_times.empty()) {
    snap.emplace(ph, cfg.snapshot_grid, p, tr, false);
    snap->set_stop(opts.stop);
    st.snapshot_q0 = snap->initial_pv();
  }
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
        s.particles = p.in_lattice_order();  // particle k of every snapshot is lattice particle k
        s.particle_q = snap->particle_pv();
        if (!p.id.empty())
          for (std::size_t k = 0; k < p.size(); ++k) s.particle_q[p.id[k]] = snap->particle_pv()[k];
        s.tracers = tr;
        rec.snapshots.push_back(std::move(s));
      }
  };
  std::optional<PvDiagnostics> pv;
  if (cfg.pv && ph.periodic) {  // the PV grid is periodic (spectral curl); none in free space
    pv.emplace(ph, cfg.pv_grid_resolved(), p, tr);
    st.pv_q0 = pv->initial_pv();
    rec.pv.push_back(pv->sample(0.0, p, tr));
    pv->set_stop(opts.stop);  // from the first step on (the loop below answers a stop before it)
  }

  // PV of the conserved field on the tracer patch (solver/diagnostics/patch_pv.hpp), with the
  // initial depth h_o of the configuration at the labels.
  std::optional<PatchPvDiagnostics> patch_pv;
  if (patch) {
    std::optional<VortexDepth> vortex;
    if (cfg.initial.kind == InitialKind::two_vortex || cfg.initial.kind == InitialKind::gaussian_vortex)
      vortex.emplace(ph, cfg.initial);
    patch_pv.emplace(ph, *patch, tr,
                     [&](double x, double y) { return initial_depth(cfg, vortex ? &*vortex : nullptr, x, y); });
    rec.patch_pv.push_back(patch_pv->sample(0.0, tr, *model));
  }

  // Restart: the quantities fixed at t = 0 were rebuilt above exactly as in the first run and
  // must agree bit for bit; then the state and the rows recorded so far are those stored.
  if (opts.resume) {
    check_resume(*opts.resume, st, n_steps);
    const RunState& r = *opts.resume;
    st.step = r.step;
    p.x = r.massive.x;
    p.y = r.massive.y;
    p.u = r.massive.u;
    p.v = r.massive.v;
    p.m = r.massive.m;
    p.id = r.massive.id;  // in the order of the sorts done so far
    tr.p.x = r.tracers.p.x;
    tr.p.y = r.tracers.p.y;
    tr.p.u = r.tracers.p.u;
    tr.p.v = r.tracers.p.v;
    sys.positions_changed();  // the field and the cached gradients are rebuilt from these positions
    // now, in the stored order, as the uninterrupted run had them at the end of this step: a sort
    // that falls due in the next step (its step - 1 a multiple of hpm.sort_every, or step 0)
    // then happens where it did there, after that step's drift, not before its first kick.
    sys.ensure_field();
    const RunConfig keep = rec.config;
    rec = r.record;
    rec.config = keep;
    rec.complete = true;  // what ended the first run is not carried over
    rec.failure.clear();
    rec.signal = 0;
  }

  const auto start = std::chrono::steady_clock::now();
  std::size_t next_out = 0;
  while (next_out < out_steps.size() && out_steps[next_out] <= st.step) ++next_out;
  long step = st.step + 1;
  auto checkpoint = [&](long done) {
    if (!opts.on_checkpoint) return;
    st.step = done;
    rec.steps = done;
    try {
      opts.on_checkpoint(st);
    } catch (const std::exception& e) {
      throw CheckpointFailure(std::string("cannot write the checkpoint after step ") + std::to_string(done) + ": " +
                              e.what());
    }
  };
  try {
    for (; step <= n_steps; ++step) {
      if (const int sig = opts.stop ? opts.stop() : 0; sig != 0) {
        rec.signal = sig;
        std::ostringstream os;
        os << "interrupted by signal " << rec.signal << " before step " << step << " (t = " << (step - 1) * cfg.dt
           << ")";
        rec.failure = os.str();
        checkpoint(step - 1);
        break;
      }
      sys.before_step(step);
      if (viscous) viscous_kick(cfg, sys, *viscous, 0.5 * cfg.dt);
      integ.step(sys, cfg.dt);
      if (viscous) viscous_kick(cfg, sys, *viscous, 0.5 * cfg.dt);
      const double t = static_cast<double>(step) * cfg.dt;
      const bool is_out = next_out < out_steps.size() && step == out_steps[next_out];
      if (step % cfg.diagnostics_every == 0 || is_out)
        diag_row(t);
      else
        track_energy();
      if (is_out) {
        noise_row(t);  // after diag_row(t): its kinetic energy is that of time t
        sample_loops(cfg, tr, loop_tracers(), t, rec.resolution_length, &C0, C0_defined, rec, nullptr, nullptr);
        if (pv) rec.pv.push_back(pv->sample(t, p, tr));
        if (patch_pv) rec.patch_pv.push_back(patch_pv->sample(t, tr, *model));  // the field is current (diag_row)
        if (snap) take_snapshot(t);
        ++next_out;
      }
      if (opts.progress) opts.progress(step, n_steps, t);
      if (opts.checkpoint_every > 0 && step % opts.checkpoint_every == 0 && step < n_steps) checkpoint(step);
    }
  } catch (const CheckpointFailure& e) {
    std::string msg = e.what();
    if (!rec.failure.empty()) msg = rec.failure + "; " + msg;
    rec.failure = msg;
    if (rec.signal == 0) ++step;  // a periodic checkpoint: its step had completed
  } catch (const StopRequested& e) {
    // Asked to stop inside the outputs of `step` (the inside tests poll the query): the state
    // is past the step but its outputs are partial, so no checkpoint is written for it; the
    // last periodic checkpoint, if any, stays the one to restart from.
    rec.signal = e.code;
    std::ostringstream os;
    os << "interrupted by signal " << e.code << " during the outputs of step " << step << " (t = " << step * cfg.dt
       << "); no checkpoint of this step";
    rec.failure = os.str();
  } catch (const std::exception& e) {
    // A numerical fault: keep what was recorded up to the last good step.
    std::ostringstream os;
    os << "numerical fault at step " << step << " (t = " << step * cfg.dt << "): " << e.what();
    rec.failure = os.str();
  }
  rec.complete = rec.failure.empty();
  rec.steps = rec.complete ? n_steps : step - 1;
  rec.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const long stepped = rec.steps - (opts.resume ? opts.resume->step : 0);
  rec.steps_per_second = rec.wall_seconds > 0 ? stepped / rec.wall_seconds : 0.0;
  return std::move(rec);
}

}  // namespace kelvin
