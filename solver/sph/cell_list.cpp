// Cell-list construction for the SPH neighbour sums (paper section 3, eqs. 3.2 and 3.6).
// See cell_list.hpp for the layout and the periodic / free-space rules.
#include "solver/sph/cell_list.hpp"

#include <algorithm>
#include <sstream>
#include <stdexcept>

namespace kelvin::sph {

namespace {

// Cells per side for a length `extent` with cells no smaller than support (1 + margin).
double cells_for(double extent, double support) {
  return std::floor(extent / (support * (1.0 + CellList::cell_margin)));
}

}  // namespace

int CellList::cell_x(double x) const {
  const int c = static_cast<int>(std::floor((x - xmin_) * inv_cell_));
  return std::clamp(c, 0, nx_ - 1);
}
int CellList::cell_y(double y) const {
  const int c = static_cast<int>(std::floor((y - ymin_) * inv_cell_));
  return std::clamp(c, 0, ny_ - 1);
}

void CellList::build(const Physics& physics, std::span<const double> x, std::span<const double> y,
                     double support, bool force_brute_force) {
  if (x.size() != y.size()) throw std::invalid_argument("CellList::build: x and y differ in size");
  if (!(support > 0.0) || !std::isfinite(support)) {
    std::ostringstream msg;
    msg << "CellList::build: the support radius must be positive and finite, got " << support;
    throw std::invalid_argument(msg.str());
  }
  if (physics.periodic && !(support < 0.5 * physics.L)) {
    std::ostringstream msg;
    msg << "CellList::build: kernel support " << support << " must be less than L/2 = "
        << 0.5 * physics.L
        << " in a periodic box (minimum-image separations would miss periodic images);"
           " reduce the smoothing length (h_factor) or increase the number of particles";
    throw std::invalid_argument(msg.str());
  }
  physics_ = physics;
  inv_L_ = 1.0 / physics.L;
  support_ = support;
  support2_ = support * support;

  const std::size_t n = x.size();
  x_.resize(n);
  y_.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    if (!std::isfinite(x[j]) || !std::isfinite(y[j])) {
      std::ostringstream msg;
      msg << "CellList::build: non-finite position of particle " << j << ": (" << x[j] << ", "
          << y[j] << ")";
      throw std::domain_error(msg.str());
    }
    x_[j] = physics.periodic ? physics.wrap_x(x[j]) : x[j];
    y_[j] = physics.periodic ? physics.wrap_y(y[j]) : y[j];
  }

  // Cell geometry. Cap the cell count at max_cells (cells enlarged, never below the support).
  const double max_cells = 4.0 * static_cast<double>(n) + 64.0;
  double ncx = 1, ncy = 1;
  if (physics.periodic) {
    double nc = cells_for(physics.L, support);
    nc = std::min(nc, std::floor(std::sqrt(max_cells)));
    ncx = ncy = nc;
    xmin_ = physics.x0;
    ymin_ = physics.y0;
    cell_size_ = nc >= 1 ? physics.L / nc : physics.L;
    brute_force_ = force_brute_force || nc < 3;  // n_cells < 3: the 3 x 3 stencil would repeat cells
  } else {
    brute_force_ = force_brute_force;
    if (n == 0) {
      xmin_ = ymin_ = 0;
      cell_size_ = support * (1.0 + cell_margin);
    } else {
      const auto [xlo, xhi] = std::minmax_element(x_.begin(), x_.end());
      const auto [ylo, yhi] = std::minmax_element(y_.begin(), y_.end());
      xmin_ = *xlo;
      ymin_ = *ylo;
      const double wx = *xhi - *xlo, wy = *yhi - *ylo;
      cell_size_ = support * (1.0 + cell_margin);
      ncx = std::floor(wx / cell_size_) + 1;
      ncy = std::floor(wy / cell_size_) + 1;
      while (ncx * ncy > max_cells) {
        cell_size_ *= 2.0;
        ncx = std::floor(wx / cell_size_) + 1;
        ncy = std::floor(wy / cell_size_) + 1;
      }
    }
  }
  inv_cell_ = 1.0 / cell_size_;

  if (brute_force_) {
    nx_ = ny_ = 0;
    return;
  }
  nx_ = static_cast<int>(ncx);
  ny_ = static_cast<int>(ncy);

  // Counting sort by cell (stable: increasing j within a cell).
  const std::size_t n_cells = static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_);
  cell_start_.assign(n_cells + 1, 0);
  cell_of_.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    const int c = cell_y(y_[j]) * nx_ + cell_x(x_[j]);
    cell_of_[j] = c;
    ++cell_start_[static_cast<std::size_t>(c) + 1];
  }
  for (std::size_t c = 0; c < n_cells; ++c) cell_start_[c + 1] += cell_start_[c];
  cursor_.assign(cell_start_.begin(), cell_start_.end() - 1);
  xs_.resize(n);
  ys_.resize(n);
  index_.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t s = cursor_[static_cast<std::size_t>(cell_of_[j])]++;
    xs_[s] = x_[j];
    ys_[s] = y_[j];
    index_[s] = j;
  }
}

}  // namespace kelvin::sph
