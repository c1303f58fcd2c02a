#pragma once
// Internal to the spline grid's kernels (spline_grid.cpp, spline_spread.cpp, spline_gather.cpp):
// the SIMD types and helpers they share, and the inline point location of SplineGrid (cell,
// stencil, cells4, stencil4). Not part of the solver's interface.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>

#include "solver/bspline.hpp"
#include "solver/spline_grid.hpp"

namespace kelvin::spline_detail {

using v4d = CubicBSpline::v4d;

// Unaligned loads and stores of four doubles through a vector type of doubles (aliasing only
// doubles: memcpy would let every store alias every pointer and count, and the compiler reload
// them all inside the kernels).
typedef double v4du __attribute__((vector_size(32), aligned(8)));
inline v4d load4(const double* p) { return *reinterpret_cast<const v4du*>(p); }
inline void store4(double* p, v4d v) { *reinterpret_cast<v4du*>(p) = v; }
typedef int v4i __attribute__((vector_size(16)));
typedef long long v4l __attribute__((vector_size(32)));
inline bool all_lanes(v4l m) {
  const v4l h = m & __builtin_shufflevector(m, m, 2, 3, 0, 1);
  return (h[0] & h[1]) != 0;
}
// locate()'s fold of s into [0, n) for four values with |s / n| < 2^30: s - n floor(s / n), and
// 0 where rounding gave n. floor(q) = trunc(q) - (q < trunc(q)), the truncation exact in int32.
inline v4d fold4(v4d s, double n) {
  const v4d q = s / n;
  const v4d tq = __builtin_convertvector(__builtin_convertvector(q, v4i), v4d);
  const v4d one = {1.0, 1.0, 1.0, 1.0}, zero = {0.0, 0.0, 0.0, 0.0};
  const v4d fl = tq - ((q < tq) ? one : zero);
  const v4d inside = (s >= 0) & (s < n) ? s : s - n * fl;
  return inside < n ? inside : zero;
}
inline double hsum(v4d v) { return (v[0] + v[1]) + (v[2] + v[3]); }
// The horizontal sums of two vectors in one reduction: (hsum(p), hsum(q)), each summed as
// (p0 + p1) + (p2 + p3) like hsum.
inline void hsum2(v4d p, v4d q, double& sp, double& sq) {
  const v4d s = __builtin_shufflevector(p, q, 0, 4, 2, 6) + __builtin_shufflevector(p, q, 1, 5, 3, 7);
  sp = s[0] + s[2];
  sq = s[1] + s[3];
}

// Two 4-wide stencils in one 8-wide vector (one AVX-512 register; two AVX ones otherwise),
// the first in lanes 0-3: the spread and gather kernels treat two directions or two points at
// once this way, lane by lane the same arithmetic as CubicBSpline::weights4.
typedef double v8d __attribute__((vector_size(64)));
template <int A>
inline v8d lane_bcast(v8d v) { return __builtin_shufflevector(v, v, A, A, A, A, 4 + A, 4 + A, 4 + A, 4 + A); }
inline v8d pair(v4d a, v4d b) { return __builtin_shufflevector(a, b, 0, 1, 2, 3, 4, 5, 6, 7); }
inline v4d low(v8d v) { return __builtin_shufflevector(v, v, 0, 1, 2, 3); }
inline v4d high(v8d v) { return __builtin_shufflevector(v, v, 4, 5, 6, 7); }
inline v8d pair_load(const double* p, const double* q) { return pair(load4(p), load4(q)); }
// (v[A] x 4, v[B] x 4)
template <int A, int B>
inline v8d spread_lanes(v4d v) { return __builtin_shufflevector(v, v, A, A, A, A, B, B, B, B); }

// weights4(a) in lanes 0-3 and weights4(b) in lanes 4-7 (w), with the derivatives (dw), for
// t = (a, a, a, a, b, b, b, b).
inline v8d weights8(v8d t) {
  constexpr v4d C0 = {1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0, 0.0};
  constexpr v4d C1 = {-0.5, 0.0, 0.5, 0.0};
  constexpr v4d C2 = {0.5, -1.0, 0.5, 0.0};
  constexpr v4d C3 = {-1.0 / 6.0, 0.5, -0.5, 1.0 / 6.0};
  return pair(C0, C0) + t * (pair(C1, C1) + t * (pair(C2, C2) + t * pair(C3, C3)));
}
inline void weights8(v8d t, v8d& w, v8d& dw) {
  constexpr v4d C1 = {-0.5, 0.0, 0.5, 0.0};
  constexpr v4d D1 = {1.0, -2.0, 1.0, 0.0};
  constexpr v4d D2 = {-0.5, 1.5, -1.5, 0.5};
  w = weights8(t);
  dw = pair(C1, C1) + t * (pair(D1, D1) + t * pair(D2, D2));
}

inline int fold(int i, int n) { return i < 0 ? i + n : (i >= n ? i - n : i); }

// Below this many points a loop stays on one thread: the fork costs more than it saves. For
// gathers this changes nothing in the results; for spreading the chunk count is then 1, which
// depends only on the point count and the thread count (both part of the configuration).
constexpr std::size_t kParallelMinPoints = 2048;
// The spread's moved ranges (a multiple of 4): 256 points, 2 KiB per coordinate.
constexpr std::size_t kMoveRange = 256;

// Grid coordinate of x folded into [0, n): node index i = floor(s) and offset t = s - i.
// False when x is not finite. The common case (a massive particle inside the box) is one
// subtraction, one multiplication and a range test; only tracers outside the box are folded.
inline bool locate(double x, double origin, double inv_dx, int n, int& i, double& t) {
  double s = (x - origin) * inv_dx;
  if (!(s >= 0 && s < n)) {
    if (!std::isfinite(s)) return false;
    s -= n * std::floor(s / n);
    if (!(s < n)) s = 0.0;  // s == n after rounding a tiny negative: the same node periodically
  }
  i = static_cast<int>(s);  // truncation is floor here: s >= 0
  t = s - i;
  return true;
}

[[noreturn]] inline void throw_non_finite() {
  throw std::domain_error("spline grid: non-finite particle or tracer position");
}

}  // namespace kelvin::spline_detail

namespace kelvin {

inline bool SplineGrid::cell(double x, double y, int& ix, int& iy, double& tx, double& ty) const {
  return spline_detail::locate(x, x0_, inv_dx_, n_, ix, tx) && spline_detail::locate(y, y0_, inv_dx_, n_, iy, ty);
}

inline bool SplineGrid::stencil(double x, double y, std::size_t& off, double& tx, double& ty) const {
  int ix, iy;
  if (!cell(x, y, ix, iy, tx, ty)) return false;
  off = static_cast<std::size_t>(ix) * np_ + iy;
  return true;
}

inline unsigned SplineGrid::cells4(const double* x, const double* y, v4l& jx, v4l& jy, v4d& tx,
                                   v4d& ty) const {
  v4d sx = (spline_detail::load4(x) - x0_) * inv_dx_, sy = (spline_detail::load4(y) - y0_) * inv_dx_;
  const double n = n_;
  const v4l inside = (sx >= 0) & (sx < n) & (sy >= 0) & (sy < n);
  // Points outside the box (unwrapped tracers) within 2^30 boxes of it: spline_detail::locate()'s fold
  // s - n floor(s / n) as SIMD, floor from truncation (exact there). NaN and farther points
  // fail the range test and go through spline_detail::locate() one by one.
  const double far = 1073741824.0 * n;
  if (!spline_detail::all_lanes(inside) && spline_detail::all_lanes((sx > -far) & (sx < far) & (sy > -far) & (sy < far))) {
    sx = spline_detail::fold4(sx, n);
    sy = spline_detail::fold4(sy, n);
  }
  if (spline_detail::all_lanes((sx >= 0) & (sx < n) & (sy >= 0) & (sy < n))) {
    // As in spline_detail::locate(): truncation is floor for s >= 0. The results stay in registers.
    jx = __builtin_convertvector(sx, v4l);
    jy = __builtin_convertvector(sy, v4l);
    tx = sx - __builtin_convertvector(jx, v4d);
    ty = sy - __builtin_convertvector(jy, v4d);
    return 0xFu;
  }
  unsigned good = 0;
  int ix[4] = {}, iy[4] = {};
  double ax[4] = {}, ay[4] = {};
  for (int p = 0; p < 4; ++p)
    if (cell(x[p], y[p], ix[p], iy[p], ax[p], ay[p])) good |= 1u << p;
  jx = v4l{ix[0], ix[1], ix[2], ix[3]};
  jy = v4l{iy[0], iy[1], iy[2], iy[3]};
  tx = spline_detail::load4(ax);
  ty = spline_detail::load4(ay);
  return good;
}

inline unsigned SplineGrid::stencil4(const double* x, const double* y, std::size_t off[4], v4d& tx,
                                     v4d& ty) const {
  v4l jx, jy;
  const unsigned good = cells4(x, y, jx, jy, tx, ty);
  const v4l o = jx * static_cast<long long>(np_) + jy;  // ix * np + iy, one multiply-add
  std::memcpy(off, &o, sizeof o);
  return good;
}

}  // namespace kelvin
