#pragma once
// The OpenMP thread count of the solver loops (spline_spread.cpp, spline_gather.cpp, integrators.cpp, SPH).
//
// kelvin runs on ONE thread unless asked for more (`--threads N` on the command line, or the
// OMP_NUM_THREADS environment variable): results are bitwise reproducible for a given thread
// count, and the default must not depend on the machine the case runs on. Spreading sums
// per-thread grids, so two thread counts agree to round-off, not bitwise (README: Determinism).
namespace kelvin {

// Largest thread count accepted by set_solver_threads (and --threads).
inline constexpr int kMaxThreads = 256;

// requested > 0: use that many threads. requested == 0: OMP_NUM_THREADS when it is set (a
// positive integer; anything else is an error naming the variable), else 1. Returns the count
// in use. Throws std::invalid_argument for requested outside [0, kMaxThreads], and when the
// build has no OpenMP and more than one thread is asked for.
int set_solver_threads(int requested = 0);

// The count the solver loops use now (1 without OpenMP).
int solver_threads();

}  // namespace kelvin
