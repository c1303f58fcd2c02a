#pragma once
// Neighbour search for the SPH sums of paper section 3: hbar(x) = sum_j m_j psi(x - X_j) (eq. 3.2)
// and grad hbar(x) (eq. 3.6) only involve the massive particles j within the kernel support of x.
//
// A uniform cell list, rebuilt every step by a counting sort into reusable vectors (no allocation
// once their capacity has been reached). Cells are at least as large as the support, so the
// neighbours of a point lie in its own cell and the 8 around it.
//   - Periodic box (Physics::periodic): n_cells per side = floor(L / (support (1 + cell_margin))),
//     cell size L / n_cells. Separations are minimum images, d = Physics::min_image(x - X_j), which
//     requires support < L/2 (else one particle would be a neighbour through two images):
//     build() throws std::invalid_argument otherwise. If n_cells < 3 the 3 x 3 stencil would
//     visit the same cell twice (double-counting images), so the list falls back to the
//     brute-force O(N^2) loop.
//   - Free space: cells cover the bounding box of the points, no wrapping, d = x - X_j. Query
//     points outside the box are fine (they simply find fewer or no neighbours).
//   - The number of cells is capped at 4 N + 64 (cells are enlarged, never shrunk below the
//     support), so a sparse set or a stray far-away particle cannot blow up memory.
// cell_margin (1e-10) keeps the cell size strictly above the support so that rounding in the
// cell index can never hide a pair at r = support - ulp (it matters for the truncated Gaussian,
// whose W' does not vanish at the cut-off).
//
// Visiting order is fixed (cells row by row, particles in increasing index within a cell), so
// every sum is deterministic. The brute-force path visits j = 0..N-1 in order.
#include <cmath>
#include <cstddef>
#include <span>
#include <vector>

#include "solver/physics.hpp"

namespace kelvin::sph {

class CellList {
 public:
  static constexpr double cell_margin = 1e-10;

  // Index the n points (x[j], y[j]) for queries within distance `support` [length].
  // Periodic positions may be unwrapped (they are folded with Physics::wrap_x/wrap_y).
  // force_brute_force: skip the cells and always use the O(N^2) loop (tests, fallback).
  // Throws std::invalid_argument for a bad support or mismatched spans, std::domain_error for a
  // non-finite position.
  void build(const Physics& physics, std::span<const double> x, std::span<const double> y,
             double support, bool force_brute_force = false);

  // Call fn(j, dx, dy, r2) for every indexed point j with r2 = dx^2 + dy^2 < support^2, where
  // (dx, dy) = min_image((xq, yq) - X_j) (periodic) or (xq, yq) - X_j (free space).
  // A non-finite query point visits nothing.
  template <class Fn>
  void for_each_neighbour(double xq, double yq, Fn&& fn) const;
  // The same set of j through the O(N^2) loop, in increasing j.
  template <class Fn>
  void for_each_neighbour_brute_force(double xq, double yq, Fn&& fn) const;

  std::size_t size() const { return x_.size(); }
  bool periodic() const { return physics_.periodic; }
  bool uses_brute_force() const { return brute_force_; }
  double support() const { return support_; }
  double cell_size() const { return cell_size_; }
  int n_cells_x() const { return nx_; }
  int n_cells_y() const { return ny_; }
  // Indexed positions in input order (folded into the box when periodic).
  std::span<const double> x() const { return x_; }
  std::span<const double> y() const { return y_; }

 private:
  int cell_x(double x) const;  // cell column of an indexed (folded) position, clamped
  int cell_y(double y) const;
  // Physics::min_image with d * (1/L) instead of d / L (the division was ~45% of the pair loop).
  // For folded points |d| < L, and the two differ only when d / L rounds across a half-integer,
  // i.e. |d| ~ L/2 > support: then both results exceed the support and the pair is dropped
  // either way. Every pair visited therefore gets bitwise the separation of Physics::min_image
  // (still exactly odd in d, so pair forces stay antisymmetric).
  double fast_min_image(double d) const { return d - physics_.L * std::nearbyint(d * inv_L_); }

  Physics physics_;
  double support_ = 0, support2_ = 0;
  double inv_L_ = 1;
  bool brute_force_ = true;
  double cell_size_ = 0, inv_cell_ = 0;
  double xmin_ = 0, ymin_ = 0;  // lower-left corner of cell (0, 0)
  int nx_ = 0, ny_ = 0;
  std::vector<double> x_, y_;               // positions, input order
  std::vector<double> xs_, ys_;             // positions sorted by cell
  std::vector<std::size_t> index_;          // sorted slot -> input index j
  std::vector<std::size_t> cell_start_;     // slots [cell_start_[c], cell_start_[c+1]) are cell c
  std::vector<std::size_t> cursor_;         // counting-sort scratch
  std::vector<int> cell_of_;                // cell of each input point (scratch)
};

template <class Fn>
void CellList::for_each_neighbour_brute_force(double xq, double yq, Fn&& fn) const {
  if (!std::isfinite(xq) || !std::isfinite(yq)) return;
  const std::size_t n = x_.size();
  if (physics_.periodic) {
    const double xw = physics_.wrap_x(xq), yw = physics_.wrap_y(yq);
    for (std::size_t j = 0; j < n; ++j) {
      const double dx = physics_.min_image(xw - x_[j]);
      const double dy = physics_.min_image(yw - y_[j]);
      const double r2 = dx * dx + dy * dy;
      if (r2 < support2_) fn(j, dx, dy, r2);
    }
  } else {
    for (std::size_t j = 0; j < n; ++j) {
      const double dx = xq - x_[j];
      const double dy = yq - y_[j];
      const double r2 = dx * dx + dy * dy;
      if (r2 < support2_) fn(j, dx, dy, r2);
    }
  }
}

template <class Fn>
void CellList::for_each_neighbour(double xq, double yq, Fn&& fn) const {
  if (brute_force_) { for_each_neighbour_brute_force(xq, yq, fn); return; }
  if (!std::isfinite(xq) || !std::isfinite(yq)) return;
  if (physics_.periodic) {
    const double xw = physics_.wrap_x(xq), yw = physics_.wrap_y(yq);
    const int cx = cell_x(xw), cy = cell_y(yw);
    for (int oy = -1; oy <= 1; ++oy) {
      const int c_y = (cy + oy + ny_) % ny_;
      for (int ox = -1; ox <= 1; ++ox) {
        const int c_x = (cx + ox + nx_) % nx_;
        const std::size_t c = static_cast<std::size_t>(c_y) * static_cast<std::size_t>(nx_) +
                              static_cast<std::size_t>(c_x);
        for (std::size_t s = cell_start_[c]; s < cell_start_[c + 1]; ++s) {
          const double dx = fast_min_image(xw - xs_[s]);
          const double dy = fast_min_image(yw - ys_[s]);
          const double r2 = dx * dx + dy * dy;
          if (r2 < support2_) fn(index_[s], dx, dy, r2);
        }
      }
    }
  } else {
    // Cell coordinates as doubles first: a far-away query must not overflow an int.
    const double fx = std::floor((xq - xmin_) * inv_cell_);
    const double fy = std::floor((yq - ymin_) * inv_cell_);
    if (fx < -1.0 || fx > nx_ || fy < -1.0 || fy > ny_) return;
    const int cx = static_cast<int>(fx), cy = static_cast<int>(fy);
    const int x_lo = cx > 0 ? cx - 1 : 0, x_hi = cx + 1 < nx_ ? cx + 1 : nx_ - 1;
    const int y_lo = cy > 0 ? cy - 1 : 0, y_hi = cy + 1 < ny_ ? cy + 1 : ny_ - 1;
    for (int c_y = y_lo; c_y <= y_hi; ++c_y) {
      for (int c_x = x_lo; c_x <= x_hi; ++c_x) {
        const std::size_t c = static_cast<std::size_t>(c_y) * static_cast<std::size_t>(nx_) +
                              static_cast<std::size_t>(c_x);
        for (std::size_t s = cell_start_[c]; s < cell_start_[c + 1]; ++s) {
          const double dx = xq - xs_[s];
          const double dy = yq - ys_[s];
          const double r2 = dx * dx + dy * dy;
          if (r2 < support2_) fn(index_[s], dx, dy, r2);
        }
      }
    }
  }
}

}  // namespace kelvin::sph
