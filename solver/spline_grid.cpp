// The periodic cubic B-spline grid (paper section 5, METHOD 2): construction, the locality
// order and the padded copy. The kernels are in spline_spread.cpp and spline_gather.cpp; see
// spline_grid.hpp for the layout, the threading and the determinism rules.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <stdexcept>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "solver/spline_grid.hpp"
#include "solver/spline_kernels.hpp"

namespace kelvin {

using namespace spline_detail;

SplineGrid::SplineGrid(int n, double L, double x0, double y0)
    : n_(n), np_(n + 3), dx_(L / n), inv_dx_(n / L), x0_(x0), y0_(y0) {
  if (n < 4) throw std::invalid_argument("spline grid: at least 4 nodes per side are needed");
  if (n > 40000) throw std::invalid_argument("spline grid: at most 40000 nodes per side");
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

}  // namespace kelvin
