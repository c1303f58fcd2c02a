// The convergence table: local orders, round-off floor, asymptotic window, GSL least-squares
// fit with standard error, 95% CI and R^2. The algorithm and its tolerances are described in
// convergence.hpp.
#include "studies/convergence.hpp"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include <gsl/gsl_cdf.h>
#include <gsl/gsl_fit.h>

namespace kelvin::study {
namespace {

std::string format_number(const char* fmt, double x) __attribute__((format(printf, 1, 0)));
std::string format_number(const char* fmt, double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, x);
  return buf;
}

std::string series_name(const Series& s) {
  std::string name = "series '" + quantity_label(s) + "' on axis '" + s.axis + "'";
  if (std::isnan(s.t_revolutions)) name += " (whole run)";
  else name += " at T = " + format_number("%g", s.t_revolutions) + " revolutions";
  return name;
}

double local_order(double e_coarse, double e_fine, double h_coarse, double h_fine) {
  const double a = std::abs(e_coarse), b = std::abs(e_fine);
  if (!(std::isfinite(a) && std::isfinite(b) && a > 0 && b > 0)) return kNaN;
  return std::log(a / b) / std::log(h_coarse / h_fine);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  if (n == 0) return kNaN;
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Local orders between consecutive entries of `idx` (indices into `pts`).
std::vector<double> window_orders(const std::vector<AnalyzedPoint>& pts,
                                  const std::vector<std::size_t>& idx) {
  std::vector<double> q;
  for (std::size_t j = 0; j + 1 < idx.size(); ++j) {
    const AnalyzedPoint& a = pts[idx[j]];
    const AnalyzedPoint& b = pts[idx[j + 1]];
    q.push_back(local_order(a.error, b.error, a.h, b.h));
  }
  return q;
}

}  // namespace

// ---- Axes ----------------------------------------------------------------------------------

const std::vector<AxisInfo>& known_axes() {
  static const std::vector<AxisInfo> axes = {
      {"M", AxisDirection::inverse, "loop resolution (points on the loop)"},
      {"N", AxisDirection::inverse, "particles per side"},
      {"dt", AxisDirection::direct, "time step"},
  };
  return axes;
}

const AxisInfo& axis_info(std::string_view axis) {
  for (const AxisInfo& a : known_axes())
    if (a.name == axis) return a;
  std::string known;
  for (const AxisInfo& a : known_axes()) known += (known.empty() ? "" : ", ") + std::string(a.name);
  throw std::invalid_argument("unknown refinement axis '" + std::string(axis) +
                              "' (known axes: " + known + ")");
}

AxisDirection axis_direction(std::string_view axis) { return axis_info(axis).direction; }

double resolution_h(std::string_view axis, double value) {
  const AxisDirection d = axis_direction(axis);
  if (!(std::isfinite(value) && value > 0))
    throw std::invalid_argument("refinement value " + format_number("%.17g", value) +
                                " on axis '" + std::string(axis) + "' must be finite and > 0");
  return d == AxisDirection::inverse ? 1.0 / value : value;
}

std::string h_rule(std::string_view axis) {
  const AxisInfo& a = axis_info(axis);
  return a.direction == AxisDirection::inverse ? "h = 1/" + std::string(a.name)
                                               : "h = " + std::string(a.name);
}

// ---- Data ----------------------------------------------------------------------------------

bool same_key(const Series& a, const Series& b) {
  const bool t_equal = (std::isnan(a.t_revolutions) && std::isnan(b.t_revolutions)) ||
                       a.t_revolutions == b.t_revolutions;
  return t_equal && a.quantity == b.quantity && a.axis == b.axis && a.variant == b.variant;
}

std::string quantity_label(const Series& s) {
  return s.variant.empty() ? s.quantity : s.quantity + "[" + s.variant + "]";
}

std::string_view to_string(FitStatus s) {
  return s == FitStatus::asymptotic ? "asymptotic" : "not asymptotic";
}

// ---- Analysis ------------------------------------------------------------------------------

SeriesAnalysis analyze(const Series& s) {
  SeriesAnalysis out;
  out.series = s;
  try {
    (void)axis_info(s.axis);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(series_name(s) + ": " + e.what());
  }

  // 1. Sort coarse -> fine.
  std::vector<AnalyzedPoint>& pts = out.points;
  for (const Point& p : s.points) {
    if (!(std::isfinite(p.value) && p.value > 0))
      throw std::invalid_argument(series_name(s) + ": refinement value " +
                                  format_number("%.17g", p.value) + " must be finite and > 0");
    AnalyzedPoint a;
    a.value = p.value;
    a.h = resolution_h(s.axis, p.value);
    a.error = p.error;
    a.annotations = p.annotations;
    pts.push_back(std::move(a));
  }
  std::stable_sort(pts.begin(), pts.end(),
                   [](const AnalyzedPoint& a, const AnalyzedPoint& b) { return a.h > b.h; });
  for (std::size_t i = 0; i + 1 < pts.size(); ++i)
    if (pts[i].h == pts[i + 1].h)
      throw std::invalid_argument(series_name(s) + ": refinement value " +
                                  format_number("%.17g", pts[i].value) + " appears twice");

  // 2. Local orders to the next finer point.
  for (std::size_t i = 0; i + 1 < pts.size(); ++i)
    pts[i].local_order = local_order(pts[i].error, pts[i + 1].error, pts[i].h, pts[i + 1].h);

  // 3. Round-off floor.
  std::vector<std::size_t> left;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const double a = std::abs(pts[i].error);
    if (!std::isfinite(a)) {
      pts[i].drop_reason = "non-finite error (" + format_number("%g", pts[i].error) + ")";
    } else if (a <= s.round_off_floor || a == 0) {
      pts[i].drop_reason = "at round-off floor (|e| = " + format_number("%.3g", a) +
                           " <= " + format_number("%.3g", s.round_off_floor) + ")";
    } else {
      left.push_back(i);
    }
  }

  // 3b. Sign: asymptotically e ~ C h^p keeps the sign of C. Points coarser than the last sign
  // change (counted from the fine end) are pre-asymptotic: the leading term does not dominate
  // there yet, and |e| near a zero crossing says nothing about the rate.
  if (!left.empty()) {
    const bool fine_sign = std::signbit(pts[left.back()].error);
    std::size_t keep_from = left.size() - 1;
    while (keep_from > 0 && std::signbit(pts[left[keep_from - 1]].error) == fine_sign) --keep_from;
    if (keep_from > 0) {
      const double at = pts[left[keep_from]].value;
      for (std::size_t j = 0; j < keep_from; ++j)
        pts[left[j]].drop_reason = "pre-asymptotic: e changes sign between " + s.axis + " = " +
                                   format_number("%g", pts[left[keep_from - 1]].value) + " and " +
                                   format_number("%g", at) + ", coarser than the points kept";
      left.erase(left.begin(), left.begin() + static_cast<std::ptrdiff_t>(keep_from));
    }
  }

  // 4. Asymptotic window: drop the coarsest while it disagrees with the finer pairs.
  const double tol = s.window_tolerance;
  while (left.size() >= 4) {
    const std::vector<double> q = window_orders(pts, left);
    const double reference = median(std::vector<double>(q.begin() + 1, q.end()));
    if (!(std::abs(q.front() - reference) > tol)) break;
    char buf[160];
    std::snprintf(buf, sizeof buf, "pre-asymptotic: local order %.2f vs %.2f for finer points",
                  q.front(), reference);
    pts[left.front()].drop_reason = buf;
    left.erase(left.begin());
  }

  Fit& fit = out.fit;
  fit.n_used = left.size();
  fit.n_dropped = pts.size() - left.size();

  // 5. Consistency of what is left.
  if (left.size() < 3) {
    fit.note = "only " + std::to_string(left.size()) + " point" + (left.size() == 1 ? "" : "s") +
               " left after the round-off floor and the window (at least 3 needed)";
  } else {
    const std::vector<double> q = window_orders(pts, left);
    const double m = median(q);
    double worst = 0;
    for (double x : q) worst = std::max(worst, std::abs(x - m));
    if (!(worst <= tol)) {
      std::string orders;
      for (double x : q) orders += (orders.empty() ? "" : ", ") + format_number("%.2f", x);
      fit.note = "local orders of the points left do not settle: " + orders + " (median " +
                 format_number("%.2f", m) + ", tolerance " + format_number("%g", tol) + ")";
    } else {
      fit.status = FitStatus::asymptotic;
    }
  }
  for (std::size_t i : left) pts[i].used = true;
  if (fit.status != FitStatus::asymptotic) return out;

  // 6. Least squares on log-log axes.
  const std::size_t n = left.size();
  std::vector<double> x(n), y(n);
  for (std::size_t j = 0; j < n; ++j) {
    x[j] = std::log(pts[left[j]].h);
    y[j] = std::log(std::abs(pts[left[j]].error));
  }
  double c0 = 0, c1 = 0, cov00 = 0, cov01 = 0, cov11 = 0, sumsq = 0;
  gsl_fit_linear(x.data(), 1, y.data(), 1, n, &c0, &c1, &cov00, &cov01, &cov11, &sumsq);
  double y_mean = 0;
  for (double v : y) y_mean += v;
  y_mean /= static_cast<double>(n);
  double ss_tot = 0;
  for (double v : y) ss_tot += (v - y_mean) * (v - y_mean);

  fit.order = c1;
  fit.log_constant = c0;
  fit.std_error = std::sqrt(std::max(cov11, 0.0));
  const double t = gsl_cdf_tdist_Pinv(0.975, static_cast<double>(n - 2));
  fit.ci_low = c1 - t * fit.std_error;
  fit.ci_high = c1 + t * fit.std_error;
  fit.r2 = ss_tot > 0 ? 1.0 - sumsq / ss_tot : (sumsq == 0 ? 1.0 : 0.0);

  if (!std::isnan(s.p_expected))
    out.within_expected = within(fit, s.p_expected - s.p_tolerance, s.p_expected + s.p_tolerance);
  return out;
}

bool within(const Fit& fit, double lo, double hi) {
  return fit.status == FitStatus::asymptotic && std::isfinite(fit.ci_low) &&
         std::isfinite(fit.ci_high) && fit.ci_low >= lo && fit.ci_high <= hi;
}

// ---- The table -----------------------------------------------------------------------------

Series& ConvergenceTable::add(Series s) {
  try {
    (void)axis_info(s.axis);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(series_name(s) + ": " + e.what());
  }
  for (const Series& t : series_)
    if (same_key(s, t)) throw std::invalid_argument(series_name(s) + " is already in the table");
  series_.push_back(std::move(s));
  return series_.back();
}

Series* ConvergenceTable::find(std::string_view quantity, std::string_view axis,
                               double t_revolutions, std::string_view variant) {
  const auto* self = this;
  return const_cast<Series*>(self->find(quantity, axis, t_revolutions, variant));
}

const Series* ConvergenceTable::find(std::string_view quantity, std::string_view axis,
                                     double t_revolutions, std::string_view variant) const {
  Series key;
  key.quantity = quantity;
  key.axis = axis;
  key.t_revolutions = t_revolutions;
  key.variant = variant;
  for (const Series& s : series_)
    if (same_key(s, key)) return &s;
  return nullptr;
}

void ConvergenceTable::set_provenance(std::string key, std::string value) {
  for (auto& kv : provenance_)
    if (kv.first == key) {
      kv.second = std::move(value);
      return;
    }
  provenance_.emplace_back(std::move(key), std::move(value));
}

std::vector<SeriesAnalysis> ConvergenceTable::analyze() const {
  std::vector<SeriesAnalysis> out;
  out.reserve(series_.size());
  for (const Series& s : series_) out.push_back(study::analyze(s));
  return out;
}

}  // namespace kelvin::study
