// Spreading and gathering on the periodic cubic B-spline grid (paper section 5, METHOD 2).
// See spline_grid.hpp for the layout, the threading and the determinism rules.
#include "solver/spline_grid.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "solver/bspline.hpp"

namespace kelvin {

namespace {

using v4d = CubicBSpline::v4d;

inline v4d load4(const double* p) {
  v4d r;
  std::memcpy(&r, p, sizeof r);
  return r;
}
inline void store4(double* p, v4d v) { std::memcpy(p, &v, sizeof v); }
inline double hsum(v4d v) { return (v[0] + v[1]) + (v[2] + v[3]); }
// The horizontal sums of two vectors in one reduction: (hsum(p), hsum(q)), each summed as
// (p0 + p1) + (p2 + p3) like hsum.
inline void hsum2(v4d p, v4d q, double& sp, double& sq) {
  const v4d s = __builtin_shufflevector(p, q, 0, 4, 2, 6) + __builtin_shufflevector(p, q, 1, 5, 3, 7);
  sp = s[0] + s[2];
  sq = s[1] + s[3];
}

inline int fold(int i, int n) { return i < 0 ? i + n : (i >= n ? i - n : i); }

// Below this many points a loop stays on one thread: the fork costs more than it saves. For
// gathers this changes nothing in the results; for spreading the chunk count is then 1, which
// depends only on the point count and the thread count (both part of the configuration).
constexpr std::size_t kParallelMinPoints = 2048;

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

int chunk_count(std::size_t points) {
#ifdef _OPENMP
  if (points >= kParallelMinPoints) return std::max(1, omp_get_max_threads());
#endif
  (void)points;
  return 1;
}

[[noreturn]] void throw_non_finite() {
  throw std::domain_error("spline grid: non-finite particle or tracer position");
}

}  // namespace

SplineGrid::SplineGrid(int n, double L, double x0, double y0)
    : n_(n), np_(n + 3), dx_(L / n), inv_dx_(n / L), x0_(x0), y0_(y0) {
  if (n < 4) throw std::invalid_argument("spline grid: at least 4 nodes per side are needed");
}

bool SplineGrid::stencil(double x, double y, std::size_t& off, double& tx, double& ty) const {
  int ix, iy;
  if (!locate(x, x0_, inv_dx_, n_, ix, tx) || !locate(y, y0_, inv_dx_, n_, iy, ty)) return false;
  off = static_cast<std::size_t>(ix) * np_ + iy;
  return true;
}

void SplineGrid::fill_padded(std::span<const double> src, std::span<double> dst) const {
  for (int P = 0; P < np_; ++P) {
    const double* row = src.data() + static_cast<std::size_t>(fold(P - 1, n_)) * n_;
    double* out = dst.data() + static_cast<std::size_t>(P) * np_;
    for (int Q = 0; Q < np_; ++Q) out[Q] = row[fold(Q - 1, n_)];
  }
}

// Eq. 5.1 and its moments: each chunk of points accumulates q_f,k psi_ij(X_k) into its own
// padded grid; then the chunks are summed in chunk order and the halo is folded.
// A point at s in [0, n) has floor ix in [0, n-1]; its nodes ix-1..ix+2 are padded rows ix..ix+3.
template <int F>
void SplineGrid::spread_impl(std::span<const double> x, std::span<const double> y,
                             std::span<const double> m, const double* u, const double* v,
                             double scale, double* const out[]) {
  const std::size_t N = x.size();
  const std::size_t ps = padded_size();
  const int chunks = chunk_count(N);
  acc_.resize(static_cast<std::size_t>(F) * chunks * ps);
  bool bad = false;
#pragma omp parallel for schedule(static, 1) num_threads(chunks) reduction(|| : bad) if (chunks > 1)
  for (int c = 0; c < chunks; ++c) {
    double* acc[F];
    for (int f = 0; f < F; ++f) {
      acc[f] = acc_.data() + (static_cast<std::size_t>(c) * F + f) * ps;
      std::fill(acc[f], acc[f] + ps, 0.0);
    }
    const std::size_t k0 = N * c / chunks, k1 = N * (c + 1) / chunks;
    for (std::size_t k = k0; k < k1; ++k) {
      std::size_t off;
      double tx, ty;
      if (!stencil(x[k], y[k], off, tx, ty)) {
        bad = true;
        continue;
      }
      const v4d wx = CubicBSpline::weights4(tx), wy = CubicBSpline::weights4(ty);
      const double q = m[k] * scale;
      if constexpr (F == 1) {
        for (int a = 0; a < 4; ++a) {
          double* row = acc[0] + off + static_cast<std::size_t>(a) * np_;
          store4(row, load4(row) + (q * wx[a]) * wy);
        }
      } else {
        const double qu = q * u[k], qv = q * v[k];
        for (int a = 0; a < 4; ++a) {
          const std::size_t r = off + static_cast<std::size_t>(a) * np_;
          const v4d w = wx[a] * wy;
          store4(acc[0] + r, load4(acc[0] + r) + q * w);
          store4(acc[1] + r, load4(acc[1] + r) + qu * w);
          store4(acc[2] + r, load4(acc[2] + r) + qv * w);
        }
      }
    }
  }
  if (bad) throw_non_finite();
  for (int f = 0; f < F; ++f) {
    double* o = out[f];
    std::fill(o, o + static_cast<std::size_t>(n_) * n_, 0.0);
    for (int P = 0; P < np_; ++P) {
      double* row = o + static_cast<std::size_t>(fold(P - 1, n_)) * n_;
      const std::size_t in = static_cast<std::size_t>(P) * np_;
      for (int Q = 0; Q < np_; ++Q) {
        double s = acc_[static_cast<std::size_t>(f) * ps + in + Q];
        for (int c = 1; c < chunks; ++c) s += acc_[(static_cast<std::size_t>(c) * F + f) * ps + in + Q];
        row[fold(Q - 1, n_)] += s;
      }
    }
  }
}

void SplineGrid::spread(std::span<const double> x, std::span<const double> y,
                        std::span<const double> m, double scale, std::span<double> out) {
  double* const o[1] = {out.data()};
  spread_impl<1>(x, y, m, nullptr, nullptr, scale, o);
}

void SplineGrid::spread3(std::span<const double> x, std::span<const double> y,
                         std::span<const double> m, std::span<const double> u,
                         std::span<const double> v, double scale, std::span<double> out_h,
                         std::span<double> out_hu, std::span<double> out_hv) {
  double* const o[3] = {out_h.data(), out_hu.data(), out_hv.data()};
  spread_impl<3>(x, y, m, u.data(), v.data(), scale, o);
}

// hbar(X_k) = sum_a sum_b g[ix+a][iy+b] wx[a] wy[b]: the four rows weighted by wx, then the
// 4-vector dotted with wy.
void SplineGrid::interpolate(const double* gp, std::span<const double> x,
                             std::span<const double> y, std::span<double> out) const {
  const auto N = static_cast<std::ptrdiff_t>(x.size());
  const std::size_t np = static_cast<std::size_t>(np_);
  bool bad = false;
#pragma omp parallel for schedule(static) reduction(|| : bad) if (x.size() >= kParallelMinPoints)
  for (std::ptrdiff_t k = 0; k < N; ++k) {
    std::size_t off;
    double tx, ty;
    if (!stencil(x[k], y[k], off, tx, ty)) {
      bad = true;
      out[k] = NAN;
      continue;
    }
    const v4d wx = CubicBSpline::weights4(tx), wy = CubicBSpline::weights4(ty);
    const double* base = gp + off;
    const v4d r = wx[0] * load4(base) + wx[1] * load4(base + np) + wx[2] * load4(base + 2 * np) +
                  wx[3] * load4(base + 3 * np);
    out[k] = hsum(r * wy);
  }
  if (bad) throw_non_finite();
}

// grad hbar(X_k) = dx^-1 sum_ab g[ix+a][iy+b] (B'(.)_a B(.)_b, B(.)_a B'(.)_b).
void SplineGrid::gradient(const double* gp, std::span<const double> x, std::span<const double> y,
                          std::span<double> gx, std::span<double> gy) const {
  const auto N = static_cast<std::ptrdiff_t>(x.size());
  const std::size_t np = static_cast<std::size_t>(np_);
  const double inv_dx = inv_dx_;
  bool bad = false;
#pragma omp parallel for schedule(static) reduction(|| : bad) if (x.size() >= kParallelMinPoints)
  for (std::ptrdiff_t k = 0; k < N; ++k) {
    std::size_t off;
    double tx, ty;
    if (!stencil(x[k], y[k], off, tx, ty)) {
      bad = true;
      gx[k] = gy[k] = NAN;
      continue;
    }
    v4d wx, dwx, wy, dwy;
    CubicBSpline::weights4(tx, wx, dwx);
    CubicBSpline::weights4(ty, wy, dwy);
    const double* base = gp + off;
    const v4d r0 = load4(base), r1 = load4(base + np), r2 = load4(base + 2 * np), r3 = load4(base + 3 * np);
    const v4d ax = dwx[0] * r0 + dwx[1] * r1 + dwx[2] * r2 + dwx[3] * r3;
    const v4d ay = wx[0] * r0 + wx[1] * r1 + wx[2] * r2 + wx[3] * r3;
    double sx, sy;
    hsum2(ax * wy, ay * dwy, sx, sy);
    gx[k] = sx * inv_dx;
    gy[k] = sy * inv_dx;
  }
  if (bad) throw_non_finite();
}

void SplineGrid::interpolate2(const double* ap, const double* bp, std::span<const double> x,
                              std::span<const double> y, std::span<double> a,
                              std::span<double> b) const {
  const auto N = static_cast<std::ptrdiff_t>(x.size());
  const std::size_t np = static_cast<std::size_t>(np_);
  bool bad = false;
#pragma omp parallel for schedule(static) reduction(|| : bad) if (x.size() >= kParallelMinPoints)
  for (std::ptrdiff_t k = 0; k < N; ++k) {
    std::size_t off;
    double tx, ty;
    if (!stencil(x[k], y[k], off, tx, ty)) {
      bad = true;
      a[k] = b[k] = NAN;
      continue;
    }
    const v4d wx = CubicBSpline::weights4(tx), wy = CubicBSpline::weights4(ty);
    v4d ra = wx[0] * load4(ap + off), rb = wx[0] * load4(bp + off);
    for (int i = 1; i < 4; ++i) {
      ra += wx[i] * load4(ap + off + i * np);
      rb += wx[i] * load4(bp + off + i * np);
    }
    hsum2(ra * wy, rb * wy, a[k], b[k]);
  }
  if (bad) throw_non_finite();
}

}  // namespace kelvin
