// Label-space adapted loops: the map Theta(s), its inverse and the pilot monitor
// (docs/method.md section 5.2).
#include "solver/loops/adapted.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace kelvin {

namespace {

constexpr double two_pi = 2 * std::numbers::pi;

// sum_k k (|a_k| + |b_k|): the bound of |rho'|.
double derivative_bound(const std::vector<double>& c) {
  double d = 0;
  for (std::size_t k = 1; 2 * k < c.size(); ++k)
    d += static_cast<double>(k) * (std::abs(c[2 * k - 1]) + std::abs(c[2 * k]));
  return d;
}

// rho(s) and sum_k [a_k sin ks + b_k (1 - cos ks)] / k, by the recurrence e^{iks} = e^{i(k-1)s} e^{is}
// (its rounding grows like k eps, far below any use made of the map).
struct Sums {
  double rho = 0, integral = 0;
};
Sums trig_sums(const std::vector<double>& c, double s) {
  Sums r{c[0], 0};
  const std::complex<double> e1{std::cos(s), std::sin(s)};
  std::complex<double> e = e1;
  for (std::size_t k = 1; 2 * k < c.size(); ++k) {
    const double a = c[2 * k - 1], b = c[2 * k], kd = static_cast<double>(k);
    r.rho += a * e.real() + b * e.imag();
    r.integral += (a * e.imag() + b * (1 - e.real())) / kd;
    e *= e1;
  }
  return r;
}

}  // namespace

double density_lower_bound(const std::vector<double>& c) {
  const std::size_t K = (c.size() - 1) / 2;
  const std::size_t G = std::max<std::size_t>(4096, 64 * K);
  double lo = INFINITY;
  for (std::size_t j = 0; j < G; ++j)
    lo = std::min(lo, trig_sums(c, two_pi * static_cast<double>(j) / static_cast<double>(G)).rho);
  return (lo - (std::numbers::pi / static_cast<double>(G)) * derivative_bound(c)) / c[0];
}

std::string density_problem(const std::vector<double>& c) {
  if (c.empty() || c.size() % 2 == 0)
    return "has " + std::to_string(c.size()) +
           " coefficients: it must list [a0, a1, b1, ..., aK, bK], an odd number >= 1";
  if (c.size() > 2 * kMaxDensityModes + 1)
    return "has " + std::to_string((c.size() - 1) / 2) + " modes: at most " + std::to_string(kMaxDensityModes) +
           " (the positivity proof costs 64 K^2 terms)";
  for (std::size_t i = 0; i < c.size(); ++i)
    if (!std::isfinite(c[i])) return "coefficient " + std::to_string(i) + " is not finite";
  if (!(c[0] > 0)) return "a0 = " + std::to_string(c[0]) + " must be > 0 (the mean density)";
  const double lb = density_lower_bound(c);
  if (!(lb > 0))
    return "is not positive everywhere (proven lower bound of rho/a0: " + std::to_string(lb) +
           "), so Theta(s) would not be monotone: the map must be strictly increasing";
  return "";
}

LabelMap::LabelMap(std::vector<double> coefficients) : c_(std::move(coefficients)) {
  const std::string why = density_problem(c_);
  if (!why.empty()) throw std::invalid_argument("the loop density " + why);
  for (std::size_t k = 1; 2 * k < c_.size(); ++k)
    bracket_ += (std::abs(c_[2 * k - 1]) + 2 * std::abs(c_[2 * k])) / static_cast<double>(k);
  bracket_ /= c_[0];
}

double LabelMap::density(double s) const { return trig_sums(c_, s).rho; }
double LabelMap::theta(double s) const { return s + trig_sums(c_, s).integral / c_[0]; }
double LabelMap::dtheta_ds(double s) const { return trig_sums(c_, s).rho / c_[0]; }

double LabelMap::s_of_theta(double th) const {
  if (uniform()) return th;
  // Theta(s) - s lies in [-P, P], so Theta(th - P) <= th <= Theta(th + P).
  double lo = th - bracket_, hi = th + bracket_, s = th;
  for (int it = 0; it < 200; ++it) {
    const Sums v = trig_sums(c_, s);
    const double f = s + v.integral / c_[0] - th;
    if (f == 0) return s;
    if (f < 0)
      lo = s;
    else
      hi = s;
    double next = s - f / (v.rho / c_[0]);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (next == s || hi - lo <= 4 * std::numeric_limits<double>::epsilon() * two_pi) return next;
    s = next;
  }
  return s;
}

std::vector<double> adapted_labels(const LabelMap& map, std::size_t M) {
  std::vector<double> s(M);
  for (std::size_t m = 0; m < M; ++m)
    s[m] = m == 0 ? 0.0 : map.s_of_theta(two_pi * static_cast<double>(m) / static_cast<double>(M));
  return s;
}

std::vector<double> adapted_density(const std::vector<PilotLoop>& loops, const LabelMap& pilot_map,
                                    const MonitorOptions& opt) {
  if (loops.empty()) throw std::invalid_argument("the pilot has no loop positions at any output time");
  if (!(opt.floor > 0 && opt.floor < 1))
    throw std::invalid_argument("floor = " + std::to_string(opt.floor) + " must lie in (0, 1)");
  if (!(opt.curvature >= 0) || !std::isfinite(opt.curvature))
    throw std::invalid_argument("curvature = " + std::to_string(opt.curvature) + " must be finite and >= 0");
  const std::size_t M = loops[0].x.size();
  if (M < 8) throw std::invalid_argument("the pilot ring has " + std::to_string(M) + " tracers: at least 8 needed");
  if (opt.modes < 1 || 2 * opt.modes >= M)
    throw std::invalid_argument("modes = " + std::to_string(opt.modes) + " must lie in [1, M/2) = [1, " +
                                std::to_string(M / 2) + ")");
  const double h = two_pi / static_cast<double>(M);
  const std::vector<double> s = adapted_labels(pilot_map, M);
  std::vector<double> dth(M), raw(M, 0.0);
  for (std::size_t m = 0; m < M; ++m) dth[m] = pilot_map.dtheta_ds(s[m]);
  std::vector<double> len(M);
  for (const PilotLoop& lp : loops) {
    if (lp.x.size() != M || lp.y.size() != M)
      throw std::invalid_argument("the pilot's loops do not all have the same number of tracers");
    double L = 0;
    for (std::size_t m = 0; m < M; ++m) {
      const std::size_t n = (m + 1) % M;
      len[m] = std::hypot(lp.x[n] - lp.x[m], lp.y[n] - lp.y[m]);
      if (!std::isfinite(len[m])) throw std::invalid_argument("the pilot's tracer positions are not finite");
      L += len[m];
    }
    if (!(L > 0)) throw std::invalid_argument("a pilot loop has zero length");
    for (std::size_t m = 0; m < M; ++m) {
      const std::size_t p = (m + M - 1) % M, n = (m + 1) % M;
      const double qx = lp.x[m] - lp.x[p], qy = lp.y[m] - lp.y[p];  // segment m - 1
      const double sx = lp.x[n] - lp.x[m], sy = lp.y[n] - lp.y[m];  // segment m
      const double tau = std::abs(std::atan2(qx * sy - qy * sx, qx * sx + qy * sy));
      const double w = dth[m] / h * ((len[p] + len[m]) / (2 * L) + opt.curvature * tau / two_pi);
      raw[m] = std::max(raw[m], w);
    }
  }
  // Floor at floor * mean (mean in s: (1/M) sum_m raw_m (ds/dtheta)_m).
  double mean = 0;
  for (std::size_t m = 0; m < M; ++m) mean += raw[m] / dth[m];
  mean /= static_cast<double>(M);
  for (double& r : raw) r = std::max(r, opt.floor * mean);
  // Fejer mean of the Fourier series: rho^_k = (1/M) sum_m raw_m e^{-i k s_m} (ds/dtheta)_m.
  const std::size_t K = opt.modes;
  std::vector<std::complex<double>> hat(K + 1, 0.0);
  for (std::size_t m = 0; m < M; ++m) {
    const double wgt = raw[m] / dth[m] / static_cast<double>(M);
    const std::complex<double> e1 = std::polar(1.0, -s[m]);
    std::complex<double> e = 1.0;
    for (std::size_t k = 0; k <= K; ++k) {
      hat[k] += wgt * e;
      e *= e1;
    }
  }
  std::vector<double> c(2 * K + 1);
  c[0] = hat[0].real();
  for (std::size_t k = 1; k <= K; ++k) {
    const double fejer = 1 - static_cast<double>(k) / static_cast<double>(K + 1);
    c[2 * k - 1] = 2 * fejer * hat[k].real();
    c[2 * k] = -2 * fejer * hat[k].imag();
  }
  // rho = a_0 (1 + r) with r's proven minimum r_min = lower bound - 1: raise a_0 to a_0' with
  // a_0' + a_0 r_min >= floor a_0', i.e. a_0' >= -a_0 r_min / (1 - floor).
  const double r_min = density_lower_bound(c) - 1;
  const double a0 = std::max(c[0], -c[0] * r_min / (1 - opt.floor));
  c[0] = a0;
  for (double& v : c) v /= a0;
  const std::string why = density_problem(c);
  if (!why.empty()) throw std::invalid_argument("the adapted density " + why);
  return c;
}

}  // namespace kelvin
