// Google Benchmark suite for HPM (METHOD 2; issue 5): the phases spread, smooth, gather, the
// tracer kick, and whole Strang steps, at 16 particles per cell from N = 128^2 (grid 32) to
// N = 1024^2 (grid 256), on the reference two-vortex state.
// Counters: ns_per_particle (wall time of one call / particles or points), particles_per_second.
// Every benchmark takes the OpenMP thread count as its last argument and measures wall time
// (UseRealTime): CPU time of the main thread would hide the other threads' work.
// Run: build/bench/bench_hpm --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// (make bench does this and writes reports/bench/).
#include <benchmark/benchmark.h>

#include <memory>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "solver/hpm/hpm_model.hpp"
#include "solver/initial.hpp"
#include "solver/integrators.hpp"
#include "solver/loops.hpp"
#include "solver/config_io.hpp"
#include "solver/run.hpp"

namespace {

using namespace kelvin;

struct State {
  RunConfig cfg;
  std::unique_ptr<Model> model;
  Particles p;
  Tracers tr;
  explicit State(int n_side, int grid, std::size_t tracers = 0) {
    cfg.n_side = n_side;
    cfg.hpm.grid = grid;
    if (tracers > 0) {
      RingSpec r;
      r.M = tracers;
      cfg.rings = {r};
    }
    model = make_model(cfg);
    p = make_lattice(cfg);
    tr = make_tracers(cfg.rings);
    set_initial_velocities(cfg, *model, p, tr.p);
  }
};

// Sets the OpenMP thread count for one benchmark and restores it afterwards.
class Threads {
 public:
  explicit Threads(benchmark::State& st, int arg) {
    const int n = static_cast<int>(st.range(arg));
#ifdef _OPENMP
    saved_ = omp_get_max_threads();
    omp_set_num_threads(n);
#else
    if (n != 1) st.SkipWithError("built without OpenMP: one thread only");
#endif
    st.counters["threads"] = n;
  }
  ~Threads() {
#ifdef _OPENMP
    omp_set_num_threads(saved_);
#endif
  }

 private:
  int saved_ = 1;
};

void set_counters(benchmark::State& st, double points) {
  st.counters["ns_per_particle"] =
      benchmark::Counter(points * 1e-9, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  st.counters["particles_per_second"] = benchmark::Counter(points, benchmark::Counter::kIsIterationInvariantRate);
  st.counters["points"] = points;  // bench_summary divides the median wall time by this
}

// Args: particles per side, grid.
void BM_HpmSpread(benchmark::State& st) {
  Threads threads(st, 2);
  State s(static_cast<int>(st.range(0)), static_cast<int>(st.range(1)));
  auto& m = dynamic_cast<HpmModel&>(*s.model);
  for (auto _ : st) {
    m.spread(s.p);
    benchmark::DoNotOptimize(m.grid_depth().data());
  }
  set_counters(st, static_cast<double>(s.p.size()));
}

// Spreading after the flow has run for a number of steps (args: side, grid, steps, sort_every,
// threads; 3000 steps are the reference case to T = 15 revolutions; sort_every 0: never sorted):
// the particles leave their cell-ordered lattice, consecutive particles share the spread's
// register window less often, and this measures what that costs (the case for sorting).
void BM_HpmSpreadAfterSteps(benchmark::State& st) {
  Threads threads(st, 4);
  State s(static_cast<int>(st.range(0)), static_cast<int>(st.range(1)));
  System sys(s.cfg.physics, *s.model, s.p, s.tr);
  sys.sort_every = st.range(3);
  const auto& it = find_integrator("strang");
  for (long i = 1; i <= st.range(2); ++i) {
    sys.before_step(i);
    it.step(sys, 0.01);
  }
  auto& m = dynamic_cast<HpmModel&>(*s.model);
  for (auto _ : st) {
    m.spread(s.p);
    benchmark::DoNotOptimize(m.grid_depth().data());
  }
  set_counters(st, static_cast<double>(s.p.size()));
}

void BM_HpmSmooth(benchmark::State& st) {
  Threads threads(st, 2);
  State s(static_cast<int>(st.range(0)), static_cast<int>(st.range(1)));
  auto& m = dynamic_cast<HpmModel&>(*s.model);
  m.spread(s.p);
  for (auto _ : st) {
    m.smooth();
    benchmark::DoNotOptimize(m.smoothed_depth().data());
  }
  set_counters(st, static_cast<double>(s.p.size()));
}

void BM_HpmGather(benchmark::State& st) {
  Threads threads(st, 2);
  State s(static_cast<int>(st.range(0)), static_cast<int>(st.range(1)));
  s.model->update(s.p);
  std::vector<double> gx(s.p.size()), gy(s.p.size());
  for (auto _ : st) {
    s.model->gradient(s.p.x, s.p.y, gx, gy);
    benchmark::DoNotOptimize(gx.data());
  }
  set_counters(st, static_cast<double>(s.p.size()));
}

// A whole Strang step (spread + smooth + gather + kicks + drift-rotate), no tracers, with the
// particles sorted by cell every hpm.sort_every steps as in a run.
void BM_HpmStrangStep(benchmark::State& st) {
  Threads threads(st, 2);
  State s(static_cast<int>(st.range(0)), static_cast<int>(st.range(1)));
  System sys(s.cfg.physics, *s.model, s.p, s.tr);
  sys.sort_every = s.cfg.hpm.sort_every;  // as kelvin run does: a sort every 50 steps, amortised
  const auto& it = find_integrator("strang");
  long step = 0;
  sys.before_step(++step);
  it.step(sys, 0.01);
  for (auto _ : st) {
    sys.before_step(++step);
    it.step(sys, 0.01);
  }
  set_counters(st, static_cast<double>(s.p.size()));
}

// Cost of tracers: a Strang step with M tracers minus the same step without, per tracer, is
// what the report compares with a particle's share of the step (gather + kick + drift).
void BM_HpmStrangStepWithTracers(benchmark::State& st) {
  Threads threads(st, 3);
  const auto M = static_cast<std::size_t>(st.range(2));
  State s(static_cast<int>(st.range(0)), static_cast<int>(st.range(1)), M);
  System sys(s.cfg.physics, *s.model, s.p, s.tr);
  sys.sort_every = s.cfg.hpm.sort_every;
  const auto& it = find_integrator("strang");
  long step = 0;
  sys.before_step(++step);
  it.step(sys, 0.01);
  for (auto _ : st) {
    sys.before_step(++step);
    it.step(sys, 0.01);
  }
  set_counters(st, static_cast<double>(s.p.size() + s.tr.size()));
}

void BM_TracerGather(benchmark::State& st) {
  Threads threads(st, 3);
  State s(static_cast<int>(st.range(0)), static_cast<int>(st.range(1)), static_cast<std::size_t>(st.range(2)));
  s.model->update(s.p);
  std::vector<double> gx(s.tr.size()), gy(s.tr.size());
  for (auto _ : st) {
    s.model->gradient(s.tr.p.x, s.tr.p.y, gx, gy);
    benchmark::DoNotOptimize(gx.data());
  }
  set_counters(st, static_cast<double>(s.tr.size()));
}

// The circulation study's one simulation (studies/circulation.toml: the reference case to
// T = 15 revolutions with 3200 tracers, diagnostics every 10 steps, PV at the output times, a
// snapshot at T = 15), as `kelvin study` runs it, without writing files. Arg: threads.
void BM_CirculationStudyRun(benchmark::State& st) {
  Threads threads(st, 0);
  const RunConfig cfg = load_config(KELVIN_SOURCE_DIR "/studies/two_vortex.toml",
                                    {"output.revolutions=[3, 6, 15]", "output.diagnostics_every=10",
                                     "output.snapshots=[15]", "output.snapshot_grid=32"});
  for (auto _ : st) {
    const RunRecord rec = run_case(cfg);
    benchmark::DoNotOptimize(rec.max_energy_rel_error);
  }
}

}  // namespace

// Args: particles per side, grid[, tracers], threads.
void sizes(benchmark::internal::Benchmark* b) {
  for (int t : {1, 2})
    for (auto [n, g] : {std::pair{128, 32}, {256, 64}, {512, 128}, {1024, 256}}) b->Args({n, g, t});
  b->Unit(benchmark::kMicrosecond)->UseRealTime();
}
BENCHMARK(BM_HpmSpread)->Apply(sizes);
BENCHMARK(BM_HpmSpreadAfterSteps)->Args({128, 32, 0, 0, 1})->Args({128, 32, 3000, 0, 1})->Args({128, 32, 3000, 50, 1})->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_HpmSmooth)->Apply(sizes);
BENCHMARK(BM_HpmGather)->Apply(sizes);
BENCHMARK(BM_HpmStrangStep)->Apply(sizes);
// 16384 tracers, as many as particles: their cost (about 0.15 ms a step) stands well above the
// run-to-run noise of a step (a few percent of 0.35 ms), which 3200 tracers would not.
BENCHMARK(BM_HpmStrangStepWithTracers)->Args({128, 32, 16384, 1})->Args({128, 32, 16384, 2})->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_TracerGather)->Args({128, 32, 3200, 1})->Args({128, 32, 3200, 2})->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_CirculationStudyRun)->Arg(1)->Arg(2)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
