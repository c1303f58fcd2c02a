#pragma once
// One run of a case: build the initial state, advance it with the chosen integrator, sample
// diagnostics, and return everything as a record. No I/O here; writers live in run_output.*.
#include <array>
#include <cstddef>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "solver/core/config.hpp"
#include "solver/core/particles.hpp"
#include "solver/diagnostics/patch_pv.hpp"
#include "solver/diagnostics/pv.hpp"
#include "solver/loops/loops.hpp"
#include "solver/run/snapshot.hpp"
#include "solver/run/stop.hpp"

namespace kelvin {

struct DiagRow {
  double t = 0;
  double mass = 0;
  double kinetic = 0, potential = 0, energy = 0;
  double energy_rel_error = 0;  // (H(t) - H(0)) / available energy (docs/method.md section 5)
  double px = 0, py = 0;        // linear momentum sum m u
  double angular =
      0;  // sum m ((X - c) x u + (f0/2) |X - c|^2) about the centre c (rotating-frame invariant); NaN if periodic
  // max over EVERY step so far (not only the rows written) of |H - H(0)| / available energy:
  // with diagnostics_every > 1 the rows alone miss the peaks between them.
  double energy_abs_max = 0;
};

struct CirculationRow {
  double t = 0;
  std::size_t ring = 0;
  std::size_t M = 0;
  double circulation = 0;
  double rel_error = 0;  // e_M(t) = (C_M(t) - C_M(0)) / C_M(0); NaN when C_M(0) is not circulation_defined (pv.hpp)
  // (1/2) sum_m |u_m + (f0/2) J X_m| |X_m+1 - X_m-1|: the sum of the quadrature's |terms|,
  // which bounds its floating-point error (studies/study_runner.hpp, circulation_round_off).
  double abs_sum = 0;
  // The other loop quadratures (solver/loops/loops.hpp; docs/method.md section 5.1), index
  // quadrature - 1: forward, fourth, spectral. The three fields above are the central sum's.
  struct Value {
    double circulation = 0, rel_error = 0, abs_sum = 0;
  };
  std::array<Value, kQuadratureCount - 1> other{};
  Value value(Quadrature q) const {
    return q == Quadrature::central ? Value{circulation, rel_error, abs_sum} : other[static_cast<std::size_t>(q) - 1];
  }
};

struct LoopRow {
  double t = 0;
  std::size_t ring = 0;
  std::size_t M = 0;
  double length = 0;          // sum of segment lengths
  double area = 0;            // signed enclosed area (shoelace; positive counter-clockwise)
  double max_turning = 0;     // largest turning angle between consecutive segments [rad]
  double max_segment_dx = 0;  // longest segment / the model's resolution length
};

// Particle-noise energy at one output time (solver/diagnostics/diagnostics.hpp particle_noise_energy):
// E_noise = sum_k m_k |u_k - u-bar(X_k)|^2 / 2 with u-bar of paper eq. 3.4 on the HPM grid, and
// the kinetic energy sum_k m_k |u_k|^2 / 2 at the same time.
struct NoiseRow {
  double t = 0;
  double noise_energy = 0;
  double kinetic = 0;
};

struct RunRecord {
  RunConfig config;
  std::vector<DiagRow> diagnostics;         // every diagnostics_every steps, plus t = 0 and the end
  std::vector<CirculationRow> circulation;  // t = 0 and every output time
  std::vector<LoopRow> loops;               // t = 0 and every output time
  std::vector<PvSample> pv;                 // t = 0 and every output time (when cfg.pv)
  std::vector<PatchPvSample> patch_pv;      // t = 0 and every output time (when cfg.patch.cells > 0)
  std::vector<Snapshot> snapshots;          // at cfg.snapshot_times
  // t = 0 and every output time, HPM only. Empty for SPH: its model evaluates the depth sum of
  // eq. 3.2 at points but not the momentum sum of eq. 3.4 (that needs the SPH neighbour search
  // inside the model); see noise_not_computed.
  std::vector<NoiseRow> noise;
  // SPH only, t = 0 and every output time: the particle-noise energy with SPH's own kernel u-bar
  // (diagnostics.hpp sph_particle_noise_energy). Kept apart from `noise`, whose growth the
  // studies' disorder indicator judges on a threshold calibrated on HPM runs.
  std::vector<NoiseRow> sph_noise;
  double available_energy = 0;      // H(0) - c0 (sum m)^2 / (2 L^2)
  double max_energy_rel_error = 0;  // max over every step of |H(t) - H(0)| / available
  double resolution_length = 0;
  std::size_t n_particles = 0, n_tracers = 0;
  long steps = 0;        // steps taken (all of them when complete)
  bool complete = true;  // false: the run stopped early (fault or signal)
  std::string failure;   // why, naming the step and time
  int signal = 0;        // the signal that stopped it, or 0
  double wall_seconds = 0;
  double steps_per_second = 0;
};

// Called after every step with (steps done, steps total, simulated time).
using ProgressFn = std::function<void(long, long, double)>;

// Everything a run carries from one step to the next (checkpoint and restart): the
// state after `step` completed steps, the quantities fixed at t = 0 and the rows recorded so
// far. Integrator scratch (the gradient Strang caches for the next step's first kick) is not
// part of it: it is recomputed from the same positions on restart, with the same bits.
struct RunState {
  long step = 0;       // completed steps; t = step * dt
  Particles massive;   // x, y, u, v, m
  Tracers tracers;     // x, y (unwrapped), u, v; rings as built from the configuration
  double energy0 = 0;  // H(0)
  double mass0 = 0;    // sum m at t = 0
  std::vector<std::vector<double>>
      circulation0;                 // C_M(0) per ring, index j kQuadratureCount + q (sample_M j, quadrature q)
  std::vector<double> pv_q0;        // q_k(0) of the PV diagnostics (empty without them)
  std::vector<double> snapshot_q0;  // q_k(0) of the snapshot plotting grid (empty without snapshots)
  RunRecord record;                 // rows so far; record.config is not part of a checkpoint
};

// A restart state that does not fit the configuration (thrown by run_case before any step).
class RestartMismatch : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RunOptions {
  ProgressFn progress;
  // Continue from this state (written by on_checkpoint of a run of the same configuration and
  // binary) instead of t = 0. The quantities at t = 0 are rebuilt from the configuration and
  // must equal the stored ones bit for bit, else RestartMismatch is thrown before any step.
  const RunState* resume = nullptr;
  // Called with the live state every checkpoint_every completed steps (0: never; not after the
  // last step) and once more when an interrupt request ends the run (the last completed step).
  // An exception from it ends the run like a fault: complete = false, the reason in failure.
  long checkpoint_every = 0;
  std::function<void(const RunState&)> on_checkpoint;
  // Polled before every step (solver/run/stop.hpp): a non-zero answer ends the run as
  // interrupted (record.signal = the answer; on_checkpoint is called with the last step).
  StopQuery stop;
};

// Validates nothing: the caller passes a configuration accepted by validate_config().
// A numerical fault (non-finite state, an unusable depth) or an interrupt request
// (app/interrupt.hpp) ends the run early: the record then holds the diagnostics up to the
// last good step, complete = false and the reason; nothing is thrown for those.
RunRecord run_case(const RunConfig& cfg, const ProgressFn& progress = {});
RunRecord run_case(const RunConfig& cfg, const RunOptions& options);

}  // namespace kelvin

#include <memory>

#include "solver/core/model.hpp"

namespace kelvin {
// The configured particle method (HPM or SPH with its kernel), not yet updated.
std::unique_ptr<Model> make_model(const RunConfig& cfg);
}  // namespace kelvin
