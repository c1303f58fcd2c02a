#pragma once
// Label-space adapted loops (docs/method.md section 5.2). A ring's M tracers are placed at
// s_m = phi(theta_m), theta_m = 2 pi m / M uniform, where s in [0, 2 pi) is the initial loop
// parameter (the angle of a circle, 2 pi times the arc-length fraction of a polyline) and
// phi = Theta^-1 the inverse of
//     Theta(s) = 2 pi int_0^s rho / int_0^2pi rho,
// rho > 0 a trigonometric polynomial (the density of tracers in s):
//     rho(s) = a_0 + sum_{k=1..K} (a_k cos ks + b_k sin ks),
//     Theta(s) = s + (1/a_0) sum_k [a_k sin ks + b_k (1 - cos ks)] / k     (exact integral),
//     dTheta/ds = rho(s) / a_0,   ds/dtheta = a_0 / rho(phi(theta)).
// Theta is entire, periodic up to the winding (Theta(s + 2 pi) = Theta(s) + 2 pi) and strictly
// increasing when rho > 0, so X(phi(theta)) is as smooth in theta as X(s) is in s and every loop
// quadrature of loops.hpp, which integrates in whatever parameter the points are uniform in
// (a . X_theta dtheta = a . X_s ds), keeps its order; the spectral sum stays spectral.
// The tracers are exact samples of the same material loop as a uniform ring's: only where the
// labels sit changes (docs/method.md section 4).
#include <cstddef>
#include <string>
#include <vector>

namespace kelvin {

// The map of one ring, from its density coefficients [a_0, a_1, b_1, ..., a_K, b_K] (odd
// length; {1}: the uniform map Theta(s) = s). The constructor checks them (density_problem).
class LabelMap {
 public:
  LabelMap() = default;  // uniform
  explicit LabelMap(std::vector<double> coefficients);

  const std::vector<double>& coefficients() const { return c_; }
  std::size_t modes() const { return (c_.size() - 1) / 2; }
  bool uniform() const { return c_.size() == 1; }

  double density(double s) const;    // rho(s)
  double theta(double s) const;      // Theta(s)
  double dtheta_ds(double s) const;  // rho(s) / a_0
  // s = phi(theta) by safeguarded Newton iteration on Theta(s) = theta (bracketed by
  // |Theta(s) - s| <= P = (1/a_0) sum_k (|a_k| + 2 |b_k|) / k, bisection whenever a Newton step
  // leaves the bracket); to round-off: |Theta(s) - theta| within a few ulp of 2 pi.
  double s_of_theta(double theta) const;

 private:
  std::vector<double> c_{1.0};
  double bracket_ = 0;  // P above
};

// The most Fourier modes K a density may have (its positivity proof below costs 64 K^2 terms).
inline constexpr std::size_t kMaxDensityModes = 1024;

// Why `coefficients` are not a valid density, or "" when they are: the length must be odd,
// >= 1 and at most 2 kMaxDensityModes + 1, every value finite, a_0 > 0, and rho > 0
// everywhere, proved on G = max(4096, 64 K)
// equally spaced points s_j: rho(s) >= min_j rho(s_j) - (pi / G) sum_k k (|a_k| + |b_k|) > 0
// (mean-value theorem, |rho'| <= sum_k k (|a_k| + |b_k|), every s within pi / G of a node).
// The reason names no field: the caller prefixes it (e.g. "rings[0].density").
std::string density_problem(const std::vector<double>& coefficients);

// The proven lower bound of rho / a_0 of the check above (can be <= 0 for a bad density).
double density_lower_bound(const std::vector<double>& coefficients);

// The labels s_m = phi(2 pi m / M), m = 0..M-1 (s_0 = 0 exactly).
std::vector<double> adapted_labels(const LabelMap& map, std::size_t M);

// The monitor of a pilot run (docs/method.md section 5.2) and the density made from it.
struct MonitorOptions {
  std::size_t modes = 64;     // K of the smoothed density
  double floor = 0.1;         // rho >= floor * a_0, in (0, 1)
  double curvature = 1.0;     // c >= 0, the weight of the turning term
};
// One pilot output time: the ring's M tracers (unwrapped, in tracer order), uniform in the
// pilot's own theta.
struct PilotLoop {
  std::vector<double> x, y;
};
// From the pilot's loops (all of one ring, all the same M >= 8) and the pilot's own map:
// at tracer m (theta_m = 2 pi m / M, s_m = phi_p(theta_m)), with l_m = |X_{m+1} - X_m|, L = sum l,
// tau_m the turning angle at m and h = 2 pi / M,
//     w_m(t) = (dtheta/ds)_m / h * [ (l_{m-1} + l_m) / (2 L) + c tau_m / (2 pi) ]
// (= |X_s| / L (1 + c kappa L / (2 pi)) with |X_s| and kappa by finite differences);
// rho_raw(s_m) = max over the pilot's output times of w_m(t), floored at floor * mean;
// then the Fejer mean of its Fourier series to K modes (coefficients by the trapezoidal rule in
// theta: rho^_k = (1/M) sum_m rho_raw,m e^(-i k s_m) (ds/dtheta)_m), a positive kernel, and
// a_0 raised if needed so that the proven lower bound (density_lower_bound) is >= floor;
// normalised to a_0 = 1. Throws std::invalid_argument (naming the option) for bad options or
// loops.
std::vector<double> adapted_density(const std::vector<PilotLoop>& loops, const LabelMap& pilot_map,
                                    const MonitorOptions& opt);

}  // namespace kelvin
