#pragma once
// Radial SPH basis functions psi(x) = Psi(|x|) of paper section 3 (Frank & Reich 2003, METHOD 2).
// They build the depth hbar(x) = sum_k m_k psi(x - X_k) (eq. 3.2), the force
// du_k/dt = -c0 grad hbar(X_k) (eq. 3.6) and the energy (c0/2) sum_{l,k} m_k m_l psi(X_l - X_k)
// (eq. 3.7). Every kernel is normalised in two dimensions, int_{R^2} psi dA = 1, so that
// int hbar dA = sum_k m_k (the total mass), and is parameterised by the smoothing length hs,
// q = r / hs.
//
// Each kernel is a struct of static functions (cf. Cabana's Spline<Order>):
//   value(r, hs)        W(r)
//   grad_factor(r, hs)  F(r) = W'(r) / r, so grad psi(d) = F(|d|) d. Written with W' = r (...)
//                       analytically, so F is finite at r = 0 and grad psi(0) = 0 (the self term
//                       of eq. 3.6 contributes nothing).
//   support()           support radius in units of hs: W = F = 0 for r >= support() * hs (the
//                       cut is tested on r itself, so it agrees with CellList's r < support()*hs;
//                       q = r / hs is clamped so that rounding never gives W < 0).
// The hot loops (SphModel) are templated on the kernel type; SphKernel and visit_kernel() turn a
// run-time SphKernelKind into that type once per call, never per pair.
//
// Kernels:
//   WendlandC2         W = 7/(4 pi hs^2) (1 - q/2)^4 (1 + 2q) for q < 2. C^2, positive definite.
//                      F = -35/(4 pi hs^4) (1 - q/2)^3.
//   CubicSplineM4      sigma = 10/(7 pi hs^2); W = sigma (1 - 1.5 q^2 + 0.75 q^3) for q < 1,
//                      sigma (2 - q)^3 / 4 for 1 <= q < 2. C^2 (W''' jumps at q = 1 and 2).
//                      F = sigma (-3 + 2.25 q) / hs^2 (q < 1), -0.75 sigma (2 - q)^2 / (r hs) (q >= 1).
//   TruncatedGaussian  W = C (exp(-q^2) - exp(-9)) for q < 3, 0 beyond: truncated at radius 3 hs
//                      and shifted down by exp(-9) so that W is continuous (zero) at the cut-off.
//                      C = 1 / (pi hs^2 (1 - 10 exp(-9))) makes the integral exactly 1:
//                      2 pi hs^2 int_0^3 (e^{-q^2} - e^{-9}) q dq = pi hs^2 (1 - e^{-9} - 9 e^{-9}).
//                      F = -2 C exp(-q^2) / hs^2. W' itself jumps at the cut-off, from
//                      -6 e^{-9} C / hs to 0: about 7.4e-4 C / hs, i.e. 8.6e-4 of max |W'|
//                      (sqrt(2) e^{-1/2} C / hs at q = 1/sqrt(2)). Negligible; the force is still
//                      exactly -grad of the energy (3.7) wherever no pair sits on the cut-off.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string_view>

#include "solver/config.hpp"

namespace kelvin::sph {

struct WendlandC2 {
  static constexpr SphKernelKind kind = SphKernelKind::wendland_c2;
  static constexpr std::string_view name = "wendland_c2";
  static constexpr double support() { return 2.0; }

  static double value(double r, double hs) {
    if (r >= 2.0 * hs) return 0.0;
    const double q = r / hs;
    const double t = std::max(1.0 - 0.5 * q, 0.0);
    const double t2 = t * t;
    return 7.0 / (4.0 * std::numbers::pi * hs * hs) * (t2 * t2) * (1.0 + 2.0 * q);
  }
  // dW/dq = sigma (1 - q/2)^3 (-2 (1 + 2q) + 2 (1 - q/2)) = -5 sigma q (1 - q/2)^3.
  static double grad_factor(double r, double hs) {
    if (r >= 2.0 * hs) return 0.0;
    const double q = r / hs;
    const double t = std::max(1.0 - 0.5 * q, 0.0);
    const double hs2 = hs * hs;
    return -35.0 / (4.0 * std::numbers::pi * hs2 * hs2) * (t * t * t);
  }
};

struct CubicSplineM4 {
  static constexpr SphKernelKind kind = SphKernelKind::cubic_spline;
  static constexpr std::string_view name = "cubic_spline";
  static constexpr double support() { return 2.0; }

  static double value(double r, double hs) {
    if (r >= 2.0 * hs) return 0.0;
    const double q = r / hs;
    const double sigma = 10.0 / (7.0 * std::numbers::pi * hs * hs);
    if (q < 1.0) return sigma * (1.0 - 1.5 * q * q + 0.75 * q * q * q);
    const double t = std::max(2.0 - q, 0.0);
    return sigma * 0.25 * (t * t * t);
  }
  // dW/dq = sigma q (-3 + 2.25 q) (q < 1), -0.75 sigma (2 - q)^2 (1 <= q < 2).
  static double grad_factor(double r, double hs) {
    if (r >= 2.0 * hs) return 0.0;
    const double q = r / hs;
    const double sigma = 10.0 / (7.0 * std::numbers::pi * hs * hs);
    if (q < 1.0) return sigma * (-3.0 + 2.25 * q) / (hs * hs);
    const double t = std::max(2.0 - q, 0.0);
    return -0.75 * sigma * (t * t) / (r * hs);  // here r >= hs (up to rounding): no 0/0
  }
};

struct TruncatedGaussian {
  static constexpr SphKernelKind kind = SphKernelKind::gaussian;
  static constexpr std::string_view name = "gaussian";
  static constexpr double support() { return 3.0; }
  static constexpr double exp_m9 = 1.2340980408667956e-4;  // exp(-9) = exp(-support^2)

  static double norm(double hs) {  // C
    return 1.0 / (std::numbers::pi * hs * hs * (1.0 - 10.0 * exp_m9));
  }
  static double value(double r, double hs) {
    if (r >= 3.0 * hs) return 0.0;
    const double q = r / hs;
    return norm(hs) * std::max(std::exp(-q * q) - exp_m9, 0.0);
  }
  // dW/dq = -2 q C exp(-q^2).
  static double grad_factor(double r, double hs) {
    if (r >= 3.0 * hs) return 0.0;
    const double q = r / hs;
    return -2.0 * norm(hs) * std::exp(-q * q) / (hs * hs);
  }
};

// psi(d) and grad psi(d) = F(|d|) d at a separation d = (dx, dy).
template <class K>
double value_at(double dx, double dy, double hs) {
  return K::value(std::sqrt(dx * dx + dy * dy), hs);
}
template <class K>
void gradient_at(double dx, double dy, double hs, double& gx, double& gy) {
  const double f = K::grad_factor(std::sqrt(dx * dx + dy * dy), hs);
  gx = f * dx;
  gy = f * dy;
}

// Call fn(K{}) with the kernel type K named by kind: one switch per call, then templated code.
template <class Fn>
decltype(auto) visit_kernel(SphKernelKind kind, Fn&& fn) {
  switch (kind) {
    case SphKernelKind::wendland_c2: return fn(WendlandC2{});
    case SphKernelKind::cubic_spline: return fn(CubicSplineM4{});
    case SphKernelKind::gaussian: return fn(TruncatedGaussian{});
  }
  throw std::invalid_argument("visit_kernel: unknown SphKernelKind");
}

inline std::string_view kernel_name(SphKernelKind kind) {
  return visit_kernel(kind, [](auto k) { return decltype(k)::name; });
}
// Support radius in units of hs.
inline double kernel_support(SphKernelKind kind) {
  return visit_kernel(kind, [](auto k) { return decltype(k)::support(); });
}

// A kernel chosen at run time, for diagnostics and tests (a switch per call: not for pair loops).
struct SphKernel {
  SphKernelKind kind = SphKernelKind::wendland_c2;
  double hs = 1.0;  // smoothing length [length]

  double value(double r) const {
    return visit_kernel(kind, [&](auto k) { return decltype(k)::value(r, hs); });
  }
  double grad_factor(double r) const {
    return visit_kernel(kind, [&](auto k) { return decltype(k)::grad_factor(r, hs); });
  }
  double support() const { return kernel_support(kind); }             // in units of hs
  double support_radius() const { return kernel_support(kind) * hs; }  // [length]
  std::string_view name() const { return kernel_name(kind); }
};

}  // namespace kelvin::sph
