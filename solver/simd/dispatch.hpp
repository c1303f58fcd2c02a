#pragma once
// Which SIMD target the kernels run on. The kernel sources (spline_spread.cpp,
// spline_gather.cpp, rotate_kernel.cpp, simd/kernels_table.cpp) are compiled once per target
// into their own namespaces from one source: on x86-64 for SSE2 (the x86-64 baseline), AVX2 + FMA
// (x86-64-v3) and AVX-512 (x86-64-v4); elsewhere (aarch64) for the baseline only; with
// KELVIN_NATIVE for -march=native only. The first call of kernels() picks the best target the
// CPU supports, or the one the environment variable KELVIN_SIMD names (sse2, avx2, avx512;
// neon / generic on other architectures). Everything else is compiled for the baseline.
//
// Why one binary with several targets rather than -march=native or Highway: the kernels are
// written with GCC/Clang vector extensions whose lanes do the same IEEE operations on every
// target, so per-target builds of the same source need no rewrite, and results per target are
// bitwise those of a whole-program build for that target (same source, same contraction into
// FMAs); Highway would mean rewriting every kernel in its types for the same instructions.
//
// Bits: with -ffp-contract=fast the AVX2 and AVX-512 kernels fuse multiply-adds and SSE2's do
// not, so results depend on the target (reproducible for a given target, configuration and
// thread count); the target is written to every output's provenance ("simd_target").
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace kelvin {
namespace spline_detail {
struct SplineKernels;
}
struct RotateKernels;
namespace sph {
struct SphKernels;
}
}  // namespace kelvin

namespace kelvin::simd {

enum class Target { baseline, avx2, avx512 };

// One target's kernels (simd/kernels_table.cpp).
struct Kernels {
  Target target;
  const spline_detail::SplineKernels* spline;
  const RotateKernels* rotate;
  const sph::SphKernels* sph;
};

// KELVIN_SIMD names an unknown target, one this binary was not built with, or one the CPU lacks.
struct TargetError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The kernels of the current target: chosen on the first call (KELVIN_SIMD or the best the CPU
// supports). Throws TargetError for a bad KELVIN_SIMD.
const Kernels& kernels();
Target target();
// "sse2", "avx2", "avx512" on x86-64 ("neon" on aarch64, "generic" elsewhere for the baseline).
const char* target_name(Target t);
const char* target_name();  // of the current target

// Targets this binary has kernels for, and those the CPU can also run (lowest first).
std::vector<Target> built_targets();
std::vector<Target> usable_targets();
bool cpu_supports(Target t);

// The target KELVIN_SIMD's value `name` selects among `usable`, with `built` the targets of the
// binary; empty `name`: the last (best) usable one. Throws TargetError, naming the variable, the
// value and the allowed values, for an unknown, unbuilt or unsupported name.
Target select_target(std::string_view name, const std::vector<Target>& built, const std::vector<Target>& usable);

// Switch the kernels to target t (tests and benchmarks; not while kernels run on other
// threads). Throws TargetError when t is not usable here.
void force_target(Target t);

}  // namespace kelvin::simd
