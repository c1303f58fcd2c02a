#pragma once
// The SIMD value types of the solver (GCC/Clang vector extensions), target-neutral: a type says
// how many doubles travel together, not which instructions carry them. A TU compiled for AVX-512
// puts a v8d in one zmm register, for AVX2 in two ymm, for SSE2 (or NEON) in four xmm; the
// arithmetic is lane by lane the same IEEE operations in every case. The helpers that operate
// on them are in simd.hpp (compiled once per target); the choice of target in dispatch.hpp.
// Only pointers and plain structs cross from one target's code to another's (a vector passed by
// value would use a different calling convention in each).
#include <cstdint>

namespace kelvin::simd {

typedef double v2d __attribute__((vector_size(16)));
typedef std::int64_t v2l __attribute__((vector_size(16)));
typedef double v4d __attribute__((vector_size(32)));
typedef long long v4l __attribute__((vector_size(32)));
typedef int v4i __attribute__((vector_size(16)));
typedef double v8d __attribute__((vector_size(64)));
typedef long long v8l __attribute__((vector_size(64)));
typedef int v8i __attribute__((vector_size(32)));
// Unaligned variants for loads and stores (aliasing only doubles: memcpy would let every store
// alias every pointer and count, and the compiler reload them all inside the kernels).
typedef double v2du __attribute__((vector_size(16), aligned(8)));
typedef double v4du __attribute__((vector_size(32), aligned(8)));
typedef double v8du __attribute__((vector_size(64), aligned(8)));

}  // namespace kelvin::simd
