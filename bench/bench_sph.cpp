// Google Benchmark suite for the SPH model (paper section 3; issue 5): neighbour build (update),
// gradient and depth at the massive particles, gradient at tracer points, and a whole
// "update + gradient" step, for each kernel at N = 64^2, 128^2, 256^2.
//
// Case: doubly periodic box L = 2 pi, n x n lattice (spacing a = L / n) jittered by up to
// +-0.35 a, masses H a^2 (1 + 20% variation), hs = 1.3 a (the reference h_factor): about 21
// neighbours for Wendland C2 and the cubic spline (support 2 hs), 48 for the Gaussian (3 hs).
// Counters: ns_per_particle (per point for the tracer case) and particles_per_second, both from
// real time; neighbours = mean number of pairs within the support per particle.
//
// Run e.g.  bench_sph --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstddef>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "solver/config.hpp"
#include "solver/particles.hpp"
#include "solver/physics.hpp"
#include "solver/sph/kernels.hpp"
#include "solver/sph/sph_model.hpp"

namespace {

using namespace kelvin;

struct Case {
  Physics physics;
  Particles p;
  double spacing = 0;
};

Case make_case(int n, unsigned seed = 2024) {
  Case c;
  const Physics& ph = c.physics;
  const double a = ph.L / n;
  c.spacing = a;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  c.p.resize(static_cast<std::size_t>(n) * static_cast<std::size_t>(n), true);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const std::size_t k = static_cast<std::size_t>(j) * static_cast<std::size_t>(n) +
                            static_cast<std::size_t>(i);
      c.p.x[k] = ph.wrap_x(ph.x0 + (i + 0.5) * a + 0.35 * a * u(rng));
      c.p.y[k] = ph.wrap_y(ph.y0 + (j + 0.5) * a + 0.35 * a * u(rng));
      c.p.m[k] = ph.H * a * a * (1.0 + 0.2 * u(rng));
    }
  return c;
}

// M points on a circle of radius L/4 about the centre, unwrapped by one period in x (tracers).
void make_ring(const Physics& ph, std::size_t M, std::vector<double>& x, std::vector<double>& y) {
  x.resize(M);
  y.resize(M);
  for (std::size_t i = 0; i < M; ++i) {
    const double t = 2 * std::numbers::pi * static_cast<double>(i) / static_cast<double>(M);
    x[i] = ph.x0 + 0.5 * ph.L + 0.25 * ph.L * std::cos(t) + ph.L;
    y[i] = ph.y0 + 0.5 * ph.L + 0.25 * ph.L * std::sin(t);
  }
}

SphOptions options(SphKernelKind kind) {
  SphOptions o;
  o.kernel = kind;
  o.h_factor = 1.3;
  return o;
}

SphKernelKind kernel_of(const benchmark::State& state) {
  return static_cast<SphKernelKind>(state.range(1));
}

double mean_neighbours(const SphModel& model, const Particles& p) {
  std::size_t pairs = 0;
  for (std::size_t k = 0; k < p.size(); ++k)
    model.cell_list().for_each_neighbour(p.x[k], p.y[k],
                                         [&](std::size_t, double, double, double) { ++pairs; });
  return static_cast<double>(pairs) / static_cast<double>(p.size());
}

void set_counters(benchmark::State& state, std::size_t points, double neighbours) {
  const double n = static_cast<double>(points);
  state.counters["ns_per_particle"] =
      benchmark::Counter(n * 1e-9, benchmark::Counter::kIsIterationInvariantRate |
                                       benchmark::Counter::kInvert);
  state.counters["particles_per_second"] =
      benchmark::Counter(n, benchmark::Counter::kIsIterationInvariantRate);
  if (neighbours > 0) state.counters["neighbours"] = neighbours;
  state.SetLabel(std::string(sph::kernel_name(kernel_of(state))));
}

// update(): fold, cell index, counting sort (the neighbour build).
void BM_SphUpdate(benchmark::State& state) {
  const Case c = make_case(static_cast<int>(state.range(0)));
  SphModel model(c.physics, options(kernel_of(state)), c.spacing);
  model.update(c.p);
  for (auto _ : state) {
    model.update(c.p);
    benchmark::ClobberMemory();
  }
  set_counters(state, c.p.size(), mean_neighbours(model, c.p));
}

// grad hbar at the massive particles (the force of eq. 3.6).
void BM_SphGradient(benchmark::State& state) {
  const Case c = make_case(static_cast<int>(state.range(0)));
  SphModel model(c.physics, options(kernel_of(state)), c.spacing);
  model.update(c.p);
  std::vector<double> gx(c.p.size()), gy(c.p.size());
  for (auto _ : state) {
    model.gradient(c.p.x, c.p.y, gx, gy);
    benchmark::DoNotOptimize(gx.data());
    benchmark::DoNotOptimize(gy.data());
    benchmark::ClobberMemory();
  }
  set_counters(state, c.p.size(), mean_neighbours(model, c.p));
}

// hbar at the massive particles (the potential energy, eq. 3.7, and diagnostics).
void BM_SphDepth(benchmark::State& state) {
  const Case c = make_case(static_cast<int>(state.range(0)));
  SphModel model(c.physics, options(kernel_of(state)), c.spacing);
  model.update(c.p);
  std::vector<double> h(c.p.size());
  for (auto _ : state) {
    model.depth(c.p.x, c.p.y, h);
    benchmark::DoNotOptimize(h.data());
    benchmark::ClobberMemory();
  }
  set_counters(state, c.p.size(), mean_neighbours(model, c.p));
}

// grad hbar at 3200 tracer points on a ring (unwrapped positions); cost per point.
void BM_SphTracerGradient(benchmark::State& state) {
  const Case c = make_case(static_cast<int>(state.range(0)));
  SphModel model(c.physics, options(kernel_of(state)), c.spacing);
  model.update(c.p);
  std::vector<double> tx, ty;
  make_ring(c.physics, 3200, tx, ty);
  std::vector<double> gx(tx.size()), gy(tx.size());
  for (auto _ : state) {
    model.gradient(tx, ty, gx, gy);
    benchmark::DoNotOptimize(gx.data());
    benchmark::ClobberMemory();
  }
  set_counters(state, tx.size(), 0.0);
}

// One SPH force evaluation of a Strang step: update() + gradient at the particles.
void BM_SphStep(benchmark::State& state) {
  const Case c = make_case(static_cast<int>(state.range(0)));
  SphModel model(c.physics, options(kernel_of(state)), c.spacing);
  std::vector<double> gx(c.p.size()), gy(c.p.size());
  model.update(c.p);
  model.gradient(c.p.x, c.p.y, gx, gy);
  for (auto _ : state) {
    model.update(c.p);
    model.gradient(c.p.x, c.p.y, gx, gy);
    benchmark::DoNotOptimize(gx.data());
    benchmark::ClobberMemory();
  }
  set_counters(state, c.p.size(), mean_neighbours(model, c.p));
}

void sizes_and_kernels(benchmark::internal::Benchmark* b) {
  for (const int kind : {static_cast<int>(SphKernelKind::wendland_c2),
                         static_cast<int>(SphKernelKind::cubic_spline),
                         static_cast<int>(SphKernelKind::gaussian)})
    for (const int n : {64, 128, 256}) b->Args({n, kind});
  b->ArgNames({"n_side", "kernel"});
  b->Unit(benchmark::kMicrosecond);
  b->UseRealTime();
}

BENCHMARK(BM_SphUpdate)->Apply(sizes_and_kernels);
BENCHMARK(BM_SphGradient)->Apply(sizes_and_kernels);
BENCHMARK(BM_SphDepth)->Apply(sizes_and_kernels);
BENCHMARK(BM_SphTracerGradient)->Apply(sizes_and_kernels);
BENCHMARK(BM_SphStep)->Apply(sizes_and_kernels);

}  // namespace

BENCHMARK_MAIN();
