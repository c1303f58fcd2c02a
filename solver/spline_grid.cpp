// Spreading and gathering on the periodic cubic B-spline grid (paper section 5, METHOD 2).
// See spline_grid.hpp for the layout, the threading and the determinism rules.
#include "solver/spline_grid.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "solver/bspline.hpp"

namespace kelvin {

namespace {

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
  if (n > 40000) throw std::invalid_argument("spline grid: at most 40000 nodes per side");
}

bool SplineGrid::cell(double x, double y, int& ix, int& iy, double& tx, double& ty) const {
  return locate(x, x0_, inv_dx_, n_, ix, tx) && locate(y, y0_, inv_dx_, n_, iy, ty);
}

bool SplineGrid::stencil(double x, double y, std::size_t& off, double& tx, double& ty) const {
  int ix, iy;
  if (!cell(x, y, ix, iy, tx, ty)) return false;
  off = static_cast<std::size_t>(ix) * np_ + iy;
  return true;
}

inline unsigned SplineGrid::cells4(const double* x, const double* y, v4l& jx, v4l& jy, v4d& tx,
                                   v4d& ty) const {
  v4d sx = (load4(x) - x0_) * inv_dx_, sy = (load4(y) - y0_) * inv_dx_;
  const double n = n_;
  const v4l inside = (sx >= 0) & (sx < n) & (sy >= 0) & (sy < n);
  // Points outside the box (unwrapped tracers) within 2^30 boxes of it: locate()'s fold
  // s - n floor(s / n) as SIMD, floor from truncation (exact there). NaN and farther points
  // fail the range test and go through locate() one by one.
  const double far = 1073741824.0 * n;
  if (!all_lanes(inside) && all_lanes((sx > -far) & (sx < far) & (sy > -far) & (sy < far))) {
    sx = fold4(sx, n);
    sy = fold4(sy, n);
  }
  if (all_lanes((sx >= 0) & (sx < n) & (sy >= 0) & (sy < n))) {
    // As in locate(): truncation is floor for s >= 0. The results stay in registers.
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
  tx = load4(ax);
  ty = load4(ay);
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

void SplineGrid::window_order(std::span<const double> x, std::span<const double> y,
                              std::vector<std::uint32_t>& order) const {
  const std::size_t N = x.size();
  if (N > UINT32_MAX) throw std::invalid_argument("spline grid: too many points to order");
  const std::uint32_t nq = static_cast<std::uint32_t>((n_ + 3) / 4);
  const std::uint32_t last = static_cast<std::uint32_t>(n_) * nq;  // the non-finite points' key
  keys_.resize(N);
  counts_.assign(static_cast<std::size_t>(last) + 2, 0);
  for (std::size_t k = 0; k < N; ++k) {
    int ix, iy;
    double tx, ty;
    const std::uint32_t key = cell(x[k], y[k], ix, iy, tx, ty)
                                  ? static_cast<std::uint32_t>(ix) * nq + static_cast<std::uint32_t>(iy >> 2)
                                  : last;
    keys_[k] = key;
    ++counts_[key + 1];
  }
  for (std::size_t b = 1; b < counts_.size(); ++b) counts_[b] += counts_[b - 1];
  order.resize(N);
  for (std::size_t k = 0; k < N; ++k) order[counts_[keys_[k]]++] = static_cast<std::uint32_t>(k);
}

void SplineGrid::fill_padded(std::span<const double> src, std::span<double> dst) const {
  for (int P = 0; P < np_; ++P) {
    const double* row = src.data() + static_cast<std::size_t>(fold(P - 1, n_)) * n_;
    double* out = dst.data() + static_cast<std::size_t>(P) * np_;
    for (int Q = 0; Q < np_; ++Q) out[Q] = row[fold(Q - 1, n_)];
  }
}

namespace {

// The register window of spread_impl (see there): F fields, 4 rows of 8 nodes each.
// kCy[r][c]: coefficient c of CubicBSpline::weights4 (C0..C3 there) in lanes r..r+3 of an
// 8-wide window, zero in the other lanes.
constexpr v8d kCy[4][4] = {
    {{1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0, 0.0, 0, 0, 0, 0},
     {-0.5, 0.0, 0.5, 0.0, 0, 0, 0, 0},
     {0.5, -1.0, 0.5, 0.0, 0, 0, 0, 0},
     {-1.0 / 6.0, 0.5, -0.5, 1.0 / 6.0, 0, 0, 0, 0}},
    {{0, 1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0, 0.0, 0, 0, 0},
     {0, -0.5, 0.0, 0.5, 0.0, 0, 0, 0},
     {0, 0.5, -1.0, 0.5, 0.0, 0, 0, 0},
     {0, -1.0 / 6.0, 0.5, -0.5, 1.0 / 6.0, 0, 0, 0}},
    {{0, 0, 1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0, 0.0, 0, 0},
     {0, 0, -0.5, 0.0, 0.5, 0.0, 0, 0},
     {0, 0, 0.5, -1.0, 0.5, 0.0, 0, 0},
     {0, 0, -1.0 / 6.0, 0.5, -0.5, 1.0 / 6.0, 0, 0}},
    {{0, 0, 0, 1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0, 0.0, 0},
     {0, 0, 0, -0.5, 0.0, 0.5, 0.0, 0},
     {0, 0, 0, 0.5, -1.0, 0.5, 0.0, 0},
     {0, 0, 0, -1.0 / 6.0, 0.5, -0.5, 1.0 / 6.0, 0}}};

// kPlace[h][r]: the shuffle of lanes 4h..4h+3 of a pair to lanes r..r+3 of a window, lane 8
// (the first of a zero vector) everywhere else.
typedef long long v8l __attribute__((vector_size(64)));
constexpr v8l kPlace[2][4] = {{{0, 1, 2, 3, 8, 8, 8, 8}, {8, 0, 1, 2, 3, 8, 8, 8}, {8, 8, 0, 1, 2, 3, 8, 8}, {8, 8, 8, 0, 1, 2, 3, 8}},
                              {{4, 5, 6, 7, 8, 8, 8, 8}, {8, 4, 5, 6, 7, 8, 8, 8}, {8, 8, 4, 5, 6, 7, 8, 8}, {8, 8, 8, 4, 5, 6, 7, 8}}};
// Lane A of v in all eight lanes.
template <int A>
inline v8d lane_all(v8d v) { return __builtin_shufflevector(v, v, A, A, A, A, A, A, A, A); }

template <int F>
struct SpreadWindow {
  static constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  double* acc[F];
  std::size_t sw;
  std::size_t cur = kNone;  // offset of the window: row ix, column 4 floor(iy / 4)
  v8d rows[F][4];

  SpreadWindow(double* const a[F], std::size_t row_width) : sw(row_width) {
    for (int f = 0; f < F; ++f) acc[f] = a[f];
  }
  void flush() {
    if (cur == kNone) return;
    for (int f = 0; f < F; ++f)
      for (int r = 0; r < 4; ++r) {
        double* p = acc[f] + cur + static_cast<std::size_t>(r) * sw;
        store4(p, low(rows[f][r]));
        store4(p + 4, high(rows[f][r]));
      }
  }
  // Stores the current window and loads window w, when they differ.
  void move_to(std::size_t w) {
    if (w == cur) return;
    flush();
    cur = w;
    for (int f = 0; f < F; ++f)
      for (int r = 0; r < 4; ++r) {
        const double* p = acc[f] + w + static_cast<std::size_t>(r) * sw;
        rows[f][r] = pair_load(p, p + 4);
      }
  }
  // F = 1, the point in lanes H..H+3 of a pair: qwx = q weights4(tx) and wy = weights4(ty),
  // computed for the two points of the pair at once (weights8). Its y weights are moved to
  // lanes r..r+3 of window w, zeros elsewhere (kPlace): the values add() would add.
  template <int H>
  void add1(std::size_t w, int r, v8d qwx, v8d wy) {
    const v8d wys = __builtin_shuffle(wy, v8d{}, kPlace[H / 4][r]);
    move_to(w);
    rows[0][0] += lane_all<H + 0>(qwx) * wys;
    rows[0][1] += lane_all<H + 1>(qwx) * wys;
    rows[0][2] += lane_all<H + 2>(qwx) * wys;
    rows[0][3] += lane_all<H + 3>(qwx) * wys;
  }
  // Adds the point of cell (ix, iy) with offsets tx, ty and charges q (and qu, qv when F = 3):
  // its window w = ix sw + 4 floor(iy / 4) and lane r = iy mod 4.
  void add(std::size_t w, int r, double tx, double ty, double q, double qu, double qv) {
    // Lane j of a window holds node 4 floor(iy/4) + j: the y weights go to lanes r..r+3,
    // r = iy mod 4, as the polynomial of CubicBSpline::weights4 with its coefficients moved
    // to those lanes (zero elsewhere): lane for lane the same arithmetic, and 0 outside.
    const v8d wys = kCy[r][0] + ty * (kCy[r][1] + ty * (kCy[r][2] + ty * kCy[r][3]));
    const v4d wx = CubicBSpline::weights4(tx);
    move_to(w);
    if constexpr (F == 1) {
      (void)qu;
      (void)qv;
      const v4d qwx = q * wx;
      rows[0][0] += qwx[0] * wys;
      rows[0][1] += qwx[1] * wys;
      rows[0][2] += qwx[2] * wys;
      rows[0][3] += qwx[3] * wys;
    } else {
      for (int r = 0; r < 4; ++r) {
        const v8d ww = wx[r] * wys;
        rows[0][r] += q * ww;
        rows[1][r] += qu * ww;
        rows[2][r] += qv * ww;
      }
    }
  }
};

}  // namespace

// Eq. 5.1 and its moments: each chunk of points accumulates q_f,k psi_ij(X_k) into its own
// padded grid; then the chunks are summed in chunk order and the halo is folded.
// A point at s in [0, n) has floor ix in [0, n-1]; its nodes ix-1..ix+2 are padded rows ix..ix+3.
//
// The accumulators have rows of sw = 4 floor((n-1)/4) + 8 doubles, cut into aligned blocks of 4.
// A point's 4 nodes of a row, columns iy..iy+3, lie in the two blocks starting at 4 floor(iy/4):
// its row contribution is written into that 8-wide window at lane iy mod 4, zeros elsewhere
// (adding 0 leaves a node as it was). The windows of consecutive points in the same row of
// cells and the same block (up to 4 cells in y) stay in registers; when the window moves, its
// blocks are stored and the new ones loaded, block for block, so every load reads exactly what
// an earlier store wrote (no partly overlapping, unforwardable stores, which is what a plain
// read-modify-write of unaligned stencil rows runs into). Each node receives the same
// contributions in the same order as point-by-point accumulation: the sums are the same.
template <int F>
void SplineGrid::spread_impl(std::span<const double> x, std::span<const double> y,
                             std::span<const double> m, const double* u, const double* v,
                             double scale, double* const out[], const MoveRange* move) {
  const std::size_t N = x.size();
  const std::size_t sw = static_cast<std::size_t>(4 * ((n_ - 1) / 4) + 8);
  const std::size_t as = static_cast<std::size_t>(np_) * sw;  // one accumulator, (n+3) rows
  const int chunks = chunk_count(N);
  acc_.resize(static_cast<std::size_t>(F) * chunks * as + 8);
  // 64-byte aligned start, so that the blocks of 4 never straddle a cache line.
  double* const acc0 = acc_.data() + ((64 - reinterpret_cast<std::uintptr_t>(acc_.data()) % 64) % 64) / sizeof(double);
  bool bad = false;
#pragma omp parallel for schedule(static, 1) num_threads(chunks) reduction(|| : bad) if (chunks > 1)
  for (int c = 0; c < chunks; ++c) {
    double* acc[F];
    for (int f = 0; f < F; ++f) {
      acc[f] = acc0 + (static_cast<std::size_t>(c) * F + f) * as;
      std::fill(acc[f], acc[f] + as, 0.0);
    }
    const std::size_t k0 = N * c / chunks, k1 = N * (c + 1) / chunks;
    const double* const px = x.data();
    const double* const py = y.data();
    const double* const pm = m.data();
    SpreadWindow<F> win(acc, sw);
    const long long swl = static_cast<long long>(sw);
    for (std::size_t k = k0; k < k1;) {
      // The points of a range of kMoveRange are moved (when `move`) and then spread, while they
      // are still in L1. The block boundaries of four are those of a spread without `move`.
      const std::size_t e = move ? std::min(k1, k + kMoveRange) : k1;
      if (move) (*move)(k, e);
      // The next block's cells are located while the current block is added (as in gradient).
      v4l jx = {}, jy = {}, jxn = {}, jyn = {};
      v4d tx = {}, ty = {}, txn = {}, tyn = {};
      unsigned good = k + 4 <= e ? cells4(px + k, py + k, jx, jy, tx, ty) : 0u;
      for (; k + 4 <= e; k += 4) {
        const unsigned goodn = k + 8 <= e ? cells4(px + k + 4, py + k + 4, jxn, jyn, txn, tyn) : 0u;
        // The windows (row ix, block 4 floor(iy / 4)) and lanes iy mod 4 of the four points.
        const v4l wv = jx * swl + (jy & ~3LL), rv = jy & 3LL;
        std::size_t w[4];
        std::memcpy(w, &wv, sizeof w);
        const v4d q = load4(pm + k) * scale;
        v4d qu = q, qv = q;
        if constexpr (F == 3) {
          qu = q * load4(u + k);
          qv = q * load4(v + k);
        }
        if (good == 0xFu && F == 1) {
          const v8d wx01 = weights8(spread_lanes<0, 1>(tx)) * spread_lanes<0, 1>(q);
          const v8d wx23 = weights8(spread_lanes<2, 3>(tx)) * spread_lanes<2, 3>(q);
          const v8d wy01 = weights8(spread_lanes<0, 1>(ty)), wy23 = weights8(spread_lanes<2, 3>(ty));
          win.template add1<0>(w[0], static_cast<int>(rv[0]), wx01, wy01);
          win.template add1<4>(w[1], static_cast<int>(rv[1]), wx01, wy01);
          win.template add1<0>(w[2], static_cast<int>(rv[2]), wx23, wy23);
          win.template add1<4>(w[3], static_cast<int>(rv[3]), wx23, wy23);
        } else if (good == 0xFu) {
          for (int p = 0; p < 4; ++p) win.add(w[p], static_cast<int>(rv[p]), tx[p], ty[p], q[p], qu[p], qv[p]);
        } else {
          for (int p = 0; p < 4; ++p) {
            if (!(good >> p & 1u)) {
              bad = true;
              continue;
            }
            win.add(w[p], static_cast<int>(rv[p]), tx[p], ty[p], q[p], qu[p], qv[p]);
          }
        }
        good = goodn;
        jx = jxn;
        jy = jyn;
        tx = txn;
        ty = tyn;
      }
      for (; k < e; ++k) {
        int ix, iy;
        double tx, ty;
        if (!cell(px[k], py[k], ix, iy, tx, ty)) {
          bad = true;
          continue;
        }
        const double q = pm[k] * scale;
        win.add(static_cast<std::size_t>(ix) * sw + static_cast<std::size_t>(iy & ~3), iy & 3, tx, ty, q,
                F == 3 ? q * u[k] : 0.0, F == 3 ? q * v[k] : 0.0);
      }
    }
    win.flush();
  }
  if (bad) throw_non_finite();
  for (int f = 0; f < F; ++f) {
    double* o = out[f];
    std::fill(o, o + static_cast<std::size_t>(n_) * n_, 0.0);
    for (int P = 0; P < np_; ++P) {
      double* row = o + static_cast<std::size_t>(fold(P - 1, n_)) * n_;
      const std::size_t in = static_cast<std::size_t>(P) * sw;
      for (int Q = 0; Q < np_; ++Q) {
        double s = acc0[static_cast<std::size_t>(f) * as + in + Q];
        for (int c = 1; c < chunks; ++c) s += acc0[(static_cast<std::size_t>(c) * F + f) * as + in + Q];
        row[fold(Q - 1, n_)] += s;
      }
    }
  }
}

void SplineGrid::spread(std::span<const double> x, std::span<const double> y,
                        std::span<const double> m, double scale, std::span<double> out,
                        const MoveRange* move) {
  double* const o[1] = {out.data()};
  spread_impl<1>(x, y, m, nullptr, nullptr, scale, o, move);
}

void SplineGrid::spread3(std::span<const double> x, std::span<const double> y,
                         std::span<const double> m, std::span<const double> u,
                         std::span<const double> v, double scale, std::span<double> out_h,
                         std::span<double> out_hu, std::span<double> out_hv) {
  double* const o[3] = {out_h.data(), out_hu.data(), out_hv.data()};
  spread_impl<3>(x, y, m, u.data(), v.data(), scale, o, nullptr);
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
// Per point: the rows combined with the x weights, ax = sum_a B'_a row_a, ay = sum_a B_a row_a,
// then the products px = ax * B(.)_b and py = ay * B'(.)_b, whose horizontal sums are gx, gy.
// The sums are done for four points at once (transpose4_sums), in the same order as hsum.
namespace {

struct GradTerms {
  v4d px, py;
};

// The four sums (v0 + v1) + (v2 + v3) of v[0..3] as one vector, each summed like hsum.
inline v4d transpose4_sums(const v4d v[4]) {
  const v4d a = __builtin_shufflevector(v[0], v[1], 0, 4, 2, 6) + __builtin_shufflevector(v[0], v[1], 1, 5, 3, 7);
  const v4d b = __builtin_shufflevector(v[2], v[3], 0, 4, 2, 6) + __builtin_shufflevector(v[2], v[3], 1, 5, 3, 7);
  return __builtin_shufflevector(a, b, 0, 1, 4, 5) + __builtin_shufflevector(a, b, 2, 3, 6, 7);
}

// Two points' stencils side by side (point p in lanes 0-3, q in lanes 4-7): every lane does
// the arithmetic of the 4-wide code (grad_terms), the same operations in the same order.
// tx, ty: the offsets of p in lanes 0-3 and of q in lanes 4-7.
inline void grad_terms2(const double* bp, const double* bq, std::size_t np, v8d tx, v8d ty, v8d& px,
                        v8d& py) {
  v8d wx, dwx, wy, dwy;
  weights8(tx, wx, dwx);
  weights8(ty, wy, dwy);
  const v8d r0 = pair_load(bp, bq), r1 = pair_load(bp + np, bq + np);
  const v8d r2 = pair_load(bp + 2 * np, bq + 2 * np), r3 = pair_load(bp + 3 * np, bq + 3 * np);
  const v8d ax = lane_bcast<0>(dwx) * r0 + lane_bcast<1>(dwx) * r1 + lane_bcast<2>(dwx) * r2 + lane_bcast<3>(dwx) * r3;
  const v8d ay = lane_bcast<0>(wx) * r0 + lane_bcast<1>(wx) * r1 + lane_bcast<2>(wx) * r2 + lane_bcast<3>(wx) * r3;
  px = ax * wy;
  py = ay * dwy;
}

// (gx0..3, gy0..3): the sums (v0 + v1) + (v2 + v3) of the four points' px and py, as hsum.
inline v8d pair_sums(v8d px01, v8d px23, v8d py01, v8d py23) {
  const v8d ex = __builtin_shufflevector(px01, px23, 0, 2, 4, 6, 8, 10, 12, 14) +
                 __builtin_shufflevector(px01, px23, 1, 3, 5, 7, 9, 11, 13, 15);
  const v8d ey = __builtin_shufflevector(py01, py23, 0, 2, 4, 6, 8, 10, 12, 14) +
                 __builtin_shufflevector(py01, py23, 1, 3, 5, 7, 9, 11, 13, 15);
  return __builtin_shufflevector(ex, ey, 0, 2, 4, 6, 8, 10, 12, 14) +
         __builtin_shufflevector(ex, ey, 1, 3, 5, 7, 9, 11, 13, 15);
}

inline GradTerms grad_terms(const double* base, std::size_t np, double tx, double ty) {
  v4d wx, dwx, wy, dwy;
  CubicBSpline::weights4(tx, wx, dwx);
  CubicBSpline::weights4(ty, wy, dwy);
  const v4d r0 = load4(base), r1 = load4(base + np), r2 = load4(base + 2 * np), r3 = load4(base + 3 * np);
  const v4d ax = dwx[0] * r0 + dwx[1] * r1 + dwx[2] * r2 + dwx[3] * r3;
  const v4d ay = wx[0] * r0 + wx[1] * r1 + wx[2] * r2 + wx[3] * r3;
  return {ax * wy, ay * dwy};
}

}  // namespace

void SplineGrid::gradient(const double* gp, std::span<const double> x, std::span<const double> y,
                          std::span<double> gx, std::span<double> gy, GridKick kick) const {
  double* const ku = kick.u;
  double* const kv = kick.v;
  const double ka = kick.a;
  const std::size_t N = x.size();
  const auto blocks = static_cast<std::ptrdiff_t>(N / 4);
  const std::size_t np = static_cast<std::size_t>(np_);
  const double inv_dx = inv_dx_;
  const v4d nan4 = {NAN, NAN, NAN, NAN};
  bool bad = false;
  // One block of four points whose stencils are known.
  auto block = [&](std::size_t k0, unsigned good, const std::size_t off[4], v4d tx, v4d ty) {
    if (good == 0xFu) {
      v8d px01, py01, px23, py23;
      grad_terms2(gp + off[0], gp + off[1], np, spread_lanes<0, 1>(tx), spread_lanes<0, 1>(ty), px01, py01);
      grad_terms2(gp + off[2], gp + off[3], np, spread_lanes<2, 3>(tx), spread_lanes<2, 3>(ty), px23, py23);
      const v8d g = pair_sums(px01, px23, py01, py23) * inv_dx;
      store4(gx.data() + k0, low(g));
      store4(gy.data() + k0, high(g));
      if (ku) {
        store4(ku + k0, load4(ku + k0) - ka * low(g));
        store4(kv + k0, load4(kv + k0) - ka * high(g));
      }
      return true;
    }
    v4d px[4], py[4];
    bool ok = true;
    for (int p = 0; p < 4; ++p) {
      if (!(good >> p & 1u)) {
        ok = false;
        px[p] = py[p] = nan4;
        continue;
      }
      const GradTerms t = grad_terms(gp + off[p], np, tx[p], ty[p]);
      px[p] = t.px;
      py[p] = t.py;
    }
    const v4d sx = transpose4_sums(px) * inv_dx, sy = transpose4_sums(py) * inv_dx;
    store4(gx.data() + k0, sx);
    store4(gy.data() + k0, sy);
    if (ku) {
      store4(ku + k0, load4(ku + k0) - ka * sx);
      store4(kv + k0, load4(kv + k0) - ka * sy);
    }
    return ok;
  };
  // Each thread takes a contiguous range of blocks and locates the next block's points while
  // it finishes the current one (the stencils of block b + 1 do not wait for block b's sums).
#pragma omp parallel reduction(|| : bad) if (N >= kParallelMinPoints)
  {
#ifdef _OPENMP
    const auto T = static_cast<std::ptrdiff_t>(omp_get_num_threads()), t = static_cast<std::ptrdiff_t>(omp_get_thread_num());
#else
    const std::ptrdiff_t T = 1, t = 0;
#endif
    const std::ptrdiff_t b0 = blocks * t / T, b1 = blocks * (t + 1) / T;
    std::size_t off[4], offn[4] = {};
    v4d tx, ty, txn = {}, tyn = {};
    unsigned good = b0 < b1 ? stencil4(x.data() + 4 * b0, y.data() + 4 * b0, off, tx, ty) : 0u;
    for (std::ptrdiff_t blk = b0; blk < b1; ++blk) {
      const std::size_t k0 = static_cast<std::size_t>(blk) * 4;
      const unsigned goodn = blk + 1 < b1 ? stencil4(x.data() + k0 + 4, y.data() + k0 + 4, offn, txn, tyn) : 0u;
      if (!block(k0, good, off, tx, ty)) bad = true;
      good = goodn;
      std::memcpy(off, offn, sizeof off);
      tx = txn;
      ty = tyn;
    }
  }
  for (std::size_t k = static_cast<std::size_t>(blocks) * 4; k < N; ++k) {
    std::size_t off;
    double tx, ty;
    if (!stencil(x[k], y[k], off, tx, ty)) {
      bad = true;
      gx[k] = gy[k] = NAN;
      continue;
    }
    const GradTerms t = grad_terms(gp + off, np, tx, ty);
    double sx, sy;
    hsum2(t.px, t.py, sx, sy);
    gx[k] = sx * inv_dx;
    gy[k] = sy * inv_dx;
    if (ku) {
      ku[k] -= ka * gx[k];
      kv[k] -= ka * gy[k];
    }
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
