#pragma once
// What every benchmark binary shares: its main() (the wait policy of solver/threads.hpp first,
// then the machine's description in Google Benchmark's JSON context) and the name of the SIMD
// target the kernels run on.
namespace kelvin::bench {

// The SIMD target of the solver's kernels ("sse2", "avx2", "avx512"). With the dispatcher
// (solver/simd/dispatch.hpp) this is its choice (KELVIN_SIMD or the best the CPU has); without
// it the kernels are the whole-build's -march code and this names the best target the build's
// compiler flags enable; kernels_dispatched() says which.
const char* simd_target();
bool kernels_dispatched();

// The CPU's SIMD flags from /proc/cpuinfo (sse2 ... avx512*, fma), space-separated.
const char* cpu_simd_flags();

// apply_wait_policy, the context (simd_target, kernels_dispatched, cpu_simd_flags, cpu_model,
// OMP_WAIT_POLICY and GOMP_SPINCOUNT as the process saw them), then Google Benchmark.
int benchmark_main(int argc, char** argv);

}  // namespace kelvin::bench
