// The 4-wide row loops of row_loop.hpp, compiled once per target into namespace ROW_LOOP_NS
// (bench/CMakeLists.txt). Self-contained on purpose: an inline function shared with the other
// translation units could be linked from this one's copy, compiled for a wider instruction set.
#include <cmath>
#include <cstddef>

#include "bench/row_loop.hpp"

namespace kelvin::bench::ROW_LOOP_NS {

namespace {

// Grid coordinate folded into [0, n): node floor(s), offset t.
inline void locate(double x, double origin, double inv_dx, int n, int& i, double& t) {
  double s = (x - origin) * inv_dx;
  if (!(s >= 0 && s < n)) {
    s -= n * std::floor(s / n);
    if (!(s < n)) s = 0.0;
  }
  i = static_cast<int>(s);
  t = s - i;
}

// w_j(t) = C0_j + t (C1_j + t (C2_j + t C3_j)), dw_j = C1_j + t (2 C2_j + t 3 C3_j) (bspline.hpp).
constexpr double C0[4] = {1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0, 0.0}, C1[4] = {-0.5, 0.0, 0.5, 0.0},
                 C2[4] = {0.5, -1.0, 0.5, 0.0}, C3[4] = {-1.0 / 6.0, 0.5, -0.5, 1.0 / 6.0};
inline void weights(double t, double w[4]) {
  for (int j = 0; j < 4; ++j) w[j] = C0[j] + t * (C1[j] + t * (C2[j] + t * C3[j]));
}
inline void weights(double t, double w[4], double dw[4]) {
  weights(t, w);
  for (int j = 0; j < 4; ++j) dw[j] = C1[j] + t * (2 * C2[j] + t * 3 * C3[j]);
}

void spread(const RowGrid& g, std::size_t count, const double* x, const double* y, const double* m, double scale,
            double* acc) {
  const std::size_t np = static_cast<std::size_t>(g.np);
  for (std::size_t q = 0; q < np * np; ++q) acc[q] = 0.0;
  for (std::size_t k = 0; k < count; ++k) {
    int ix, iy;
    double tx, ty, wx[4], wy[4];
    locate(x[k], g.x0, g.inv_dx, g.n, ix, tx);
    locate(y[k], g.y0, g.inv_dx, g.n, iy, ty);
    weights(tx, wx);
    weights(ty, wy);
    const double c = scale * m[k];
    for (int j = 0; j < 4; ++j) wy[j] *= c;
    double* row = acc + static_cast<std::size_t>(ix) * np + iy;  // node (ix - 1, iy - 1) padded
    for (int a = 0; a < 4; ++a, row += np)
      for (int b = 0; b < 4; ++b) row[b] += wx[a] * wy[b];
  }
}

void gradient(const RowGrid& g, std::size_t count, const double* gp, const double* x, const double* y, double* gx,
              double* gy) {
  const std::size_t np = static_cast<std::size_t>(g.np);
  for (std::size_t k = 0; k < count; ++k) {
    int ix, iy;
    double tx, ty, wx[4], wy[4], dwx[4], dwy[4];
    locate(x[k], g.x0, g.inv_dx, g.n, ix, tx);
    locate(y[k], g.y0, g.inv_dx, g.n, iy, ty);
    weights(tx, wx, dwx);
    weights(ty, wy, dwy);
    // Rows weighted in x, four columns at a time; then the columns weighted in y.
    double ax[4] = {}, ay[4] = {};
    const double* row = gp + static_cast<std::size_t>(ix) * np + iy;
    for (int a = 0; a < 4; ++a, row += np)
      for (int b = 0; b < 4; ++b) {
        ax[b] += dwx[a] * row[b];
        ay[b] += wx[a] * row[b];
      }
    double sx = 0, sy = 0;
    for (int b = 0; b < 4; ++b) {
      sx += ax[b] * wy[b];
      sy += ay[b] * dwy[b];
    }
    gx[k] = sx * g.inv_dx;
    gy[k] = sy * g.inv_dx;
  }
}

}  // namespace

extern const RowLoops loops;
const RowLoops loops = {ROW_LOOP_TARGET, &spread, &gradient};

}  // namespace kelvin::bench::ROW_LOOP_NS
