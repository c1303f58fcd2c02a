// Google Benchmark suite for HPM (METHOD 2; issue 5): the phases spread, smooth, gather, the
// tracer kick, and whole Strang steps, at 16 particles per cell from N = 128^2 (grid 32) to
// N = 1024^2 (grid 256), on the reference two-vortex state.
// Counters: ns_per_particle (wall time of one call / particles or points), particles_per_second.
// Run: build/bench/bench_hpm --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// (make bench does this and writes reports/bench/).
#include <benchmark/benchmark.h>

#include <memory>
#include <vector>

#include "solver/hpm/hpm_model.hpp"
#include "solver/initial.hpp"
#include "solver/integrators.hpp"
#include "solver/loops.hpp"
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

void set_counters(benchmark::State& st, double points) {
  st.counters["ns_per_particle"] =
      benchmark::Counter(points * 1e-9, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  st.counters["particles_per_second"] = benchmark::Counter(points, benchmark::Counter::kIsIterationInvariantRate);
}

// Args: particles per side, grid.
void BM_HpmSpread(benchmark::State& st) {
  State s(static_cast<int>(st.range(0)), static_cast<int>(st.range(1)));
  auto& m = dynamic_cast<HpmModel&>(*s.model);
  for (auto _ : st) {
    m.spread(s.p);
    benchmark::DoNotOptimize(m.grid_depth().data());
  }
  set_counters(st, static_cast<double>(s.p.size()));
}

void BM_HpmSmooth(benchmark::State& st) {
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
  State s(static_cast<int>(st.range(0)), static_cast<int>(st.range(1)));
  s.model->update(s.p);
  std::vector<double> gx(s.p.size()), gy(s.p.size());
  for (auto _ : st) {
    s.model->gradient(s.p.x, s.p.y, gx, gy);
    benchmark::DoNotOptimize(gx.data());
  }
  set_counters(st, static_cast<double>(s.p.size()));
}

// A whole Strang step (spread + smooth + gather + kicks + drift-rotate), no tracers.
void BM_HpmStrangStep(benchmark::State& st) {
  State s(static_cast<int>(st.range(0)), static_cast<int>(st.range(1)));
  System sys(s.cfg.physics, *s.model, s.p, s.tr);
  const auto& it = find_integrator("strang");
  it.step(sys, 0.01);
  for (auto _ : st) it.step(sys, 0.01);
  set_counters(st, static_cast<double>(s.p.size()));
}

// Cost of tracers: a Strang step with M tracers minus the same step without, per tracer, is
// what the report compares with a particle's share of the step (gather + kick + drift).
void BM_HpmStrangStepWithTracers(benchmark::State& st) {
  const auto M = static_cast<std::size_t>(st.range(2));
  State s(static_cast<int>(st.range(0)), static_cast<int>(st.range(1)), M);
  System sys(s.cfg.physics, *s.model, s.p, s.tr);
  const auto& it = find_integrator("strang");
  it.step(sys, 0.01);
  for (auto _ : st) it.step(sys, 0.01);
  set_counters(st, static_cast<double>(s.p.size() + s.tr.size()));
}

void BM_TracerGather(benchmark::State& st) {
  State s(static_cast<int>(st.range(0)), static_cast<int>(st.range(1)), static_cast<std::size_t>(st.range(2)));
  s.model->update(s.p);
  std::vector<double> gx(s.tr.size()), gy(s.tr.size());
  for (auto _ : st) {
    s.model->gradient(s.tr.p.x, s.tr.p.y, gx, gy);
    benchmark::DoNotOptimize(gx.data());
  }
  set_counters(st, static_cast<double>(s.tr.size()));
}

}  // namespace

BENCHMARK(BM_HpmSpread)->Args({128, 32})->Args({256, 64})->Args({512, 128})->Args({1024, 256})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HpmSmooth)->Args({128, 32})->Args({256, 64})->Args({512, 128})->Args({1024, 256})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HpmGather)->Args({128, 32})->Args({256, 64})->Args({512, 128})->Args({1024, 256})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HpmStrangStep)->Args({128, 32})->Args({256, 64})->Args({512, 128})->Args({1024, 256})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HpmStrangStepWithTracers)->Args({128, 32, 3200})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TracerGather)->Args({128, 32, 3200})->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
