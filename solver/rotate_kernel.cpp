// The rotation sweep's kernel (rotate_kernel.hpp), compiled once per SIMD target: eight
// particles as v8d values (one AVX-512 register, two AVX2 ones, four SSE2 ones; the same
// operations lane by lane on every target).
#include "solver/rotate_kernel.hpp"

#include "solver/simd/simd.hpp"

namespace kelvin::KELVIN_SIMD_NS {

namespace {

constexpr std::size_t kW = 8;

// Physics::wrap for coordinates at most one box outside: x - L k with k = floor(d / L) in
// {-1, 0, 1}, d = x - x0, which for d in [-L, 2L) is k = (d >= L) - (d < 0) exactly (fl(d/L)
// crosses an integer exactly where d/L does there), without the division. Eight coordinates at
// once as SIMD values (GCC's vectoriser does not turn the scalar form into selects).
// `far` gets lanes set where d lies outside that range (a particle that crossed more than a box
// in one step, or NaN); the caller then folds its range again with Physics::wrap.
inline v8d fold_once8(v8d x, double x0, double L, v8l& far) {
  const v8d d = x - x0;
  far |= ~((d >= -L) & (d < 2 * L));
  const v8d one = v8d{} + 1.0, zero = v8d{};
  const v8d k = ((d >= L) ? one : zero) - ((d < 0) ? one : zero);
  return x - L * k;
}

// Eight particles of the sweep: kick (when Kick), drift-rotate, fold (when Wrap).
template <bool Kick, bool Wrap>
inline void rotate8(double* x, double* y, double* u, double* v, const double* gx, const double* gy,
                    const RotateCoeffs& k, v8l& far) {
  v8d U = load8(u), V = load8(v);
  if constexpr (Kick) {
    U -= k.a * load8(gx);
    V -= k.a * load8(gy);
  }
  const v8d X = load8(x) + (k.S * U + k.C * V), Y = load8(y) + (-k.C * U + k.S * V);
  if constexpr (Wrap) {
    store8(x, fold_once8(X, k.x0, k.L, far));
    store8(y, fold_once8(Y, k.y0, k.L, far));
  } else {
    store8(x, X);
    store8(y, Y);
  }
  store8(u, k.c * U + k.s * V);
  store8(v, -k.s * U + k.c * V);
}

template <bool Kick, bool Wrap>
bool rotate_range(std::size_t i0, std::size_t i1, double* px, double* py, double* pu, double* pv,
                  const double* gx, const double* gy, const RotateCoeffs& k) {
  v8l far = {};
  std::size_t i = i0;
  for (; i + kW <= i1; i += kW)
    rotate8<Kick, Wrap>(px + i, py + i, pu + i, pv + i, Kick ? gx + i : nullptr, Kick ? gy + i : nullptr,
                        k, far);
  if (i < i1) {
    double t[6][kW];
    double* const src[6] = {px, py, pu, pv, const_cast<double*>(gx), const_cast<double*>(gy)};
    const int arrays = Kick ? 6 : 4;
    for (int a = 0; a < arrays; ++a)
      for (std::size_t j = 0; j < kW; ++j) t[a][j] = src[a][i + j < i1 ? i + j : i1 - 1];
    rotate8<Kick, Wrap>(t[0], t[1], t[2], t[3], t[4], t[5], k, far);
    for (int a = 0; a < 4; ++a)
      for (std::size_t j = 0; i + j < i1; ++j) src[a][i + j] = t[a][j];
  }
  return Wrap && any_lane(far);
}

}  // namespace

const RotateKernels rotate_kernels = {{{&rotate_range<false, false>, &rotate_range<false, true>},
                                       {&rotate_range<true, false>, &rotate_range<true, true>}}};

}  // namespace kelvin::KELVIN_SIMD_NS
