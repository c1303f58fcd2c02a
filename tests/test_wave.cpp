// A small plane inertia-gravity wave in HPM oscillates at the frequency of the linear dispersion
// relation of the discrete smoothed system,
//     omega^2 = f0^2 + c0 H |k|^2 K(k).
// Derivation of K (docs/method.md section 2 steps 1-4, linearised about a uniform lattice): spreading a density
// mode e^{ik.x} with the tensor B-spline multiplies it by T(k) = prod_d sinc^4(k_d dx / 2)
// (sinc z = sin z / z: the Fourier transform of B(x/dx)/dx); sampling on the grid keeps the
// mode; smoothing multiplies by 1/(1 + alpha^2 |k|^2); interpolating back with psi multiplies by
// T(k) again. So K(k) = T(k)^2 / (1 + alpha^2 |k|^2). Neglected: aliases of the particle lattice
// (modes k + 2 pi p / dp, p != 0) that fold back onto k on the grid; with 2 particles per cell
// side their weight is sinc^4 at ~2 pi, below 1e-7 relative.
// Tolerance 2e-4 on omega: Strang's phase error is (omega dt)^2 / 24 <= 5e-5 at dt = 0.0025, the
// zero-crossing interpolation adds less, and the amplitude 1e-4 makes nonlinear shifts ~1e-8.
// The continuous relation (K = 1) is 3-15% off for these modes, far outside the tolerance.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "test_support.hpp"

using namespace kelvin;
using kelvin::testing::Sim;

namespace {
constexpr double kPi = std::numbers::pi;

double sinc(double z) { return z == 0 ? 1.0 : std::sin(z) / z; }

double discrete_omega(const RunConfig& c, double kx, double ky) {
  const double dx = c.physics.L / c.hpm.grid, alpha = c.hpm.alpha_dx * dx;
  const double T = std::pow(sinc(0.5 * kx * dx), 4) * std::pow(sinc(0.5 * ky * dx), 4);
  const double k2 = kx * kx + ky * ky;
  const double K = T * T / (1 + alpha * alpha * k2);
  return std::sqrt(c.physics.f0 * c.physics.f0 + c.physics.c0 * c.physics.H * k2 * K);
}

// Frequency of the wave from zero crossings of the velocity projection
// P(t) = sum_k m_k (u_k . khat) cos(k . X_k). The balanced (zero-frequency) part of the state
// has no divergent velocity along khat, so P is a pure oscillation cos(omega t).
double measured_omega(int mx, int my, double& predicted, double& continuous) {
  RunConfig c;
  c.n_side = 64;
  c.hpm.grid = 32;
  c.initial.kind = InitialKind::wave;
  c.initial.mode = {mx, my};
  c.initial.amplitude = 1e-4;
  Sim s(c);
  const double kx = 2 * kPi * mx / c.physics.L, ky = 2 * kPi * my / c.physics.L;
  const double kn = std::hypot(kx, ky);
  predicted = discrete_omega(c, kx, ky);
  continuous = std::sqrt(c.physics.f0 * c.physics.f0 + c.physics.c0 * c.physics.H * kn * kn);
  auto P = [&] {
    double sum = 0;
    for (std::size_t k = 0; k < s.p.size(); ++k)
      sum += s.p.m[k] * (s.p.u[k] * kx + s.p.v[k] * ky) / kn * std::cos(kx * s.p.x[k] + ky * s.p.y[k]);
    return sum;
  };
  const double dt = 0.0025;
  const auto& it = find_integrator("strang");
  const long n = std::lround(10 * 2 * kPi / predicted / dt);
  double prev = P(), t_first = -1, t_last = -1;
  int crossings = 0;
  for (long i = 1; i <= n; ++i) {
    it.step(*s.sys, dt);
    const double cur = P();
    if ((prev < 0) != (cur < 0)) {
      const double tc = (i - 1) * dt + dt * prev / (prev - cur);
      if (crossings == 0) t_first = tc;
      t_last = tc;
      ++crossings;
    }
    prev = cur;
  }
  if (crossings < 3) return NAN;
  return kPi * (crossings - 1) / (t_last - t_first);  // half a period between crossings
}
}  // namespace

TEST(Wave, FrequencyMatchesDiscreteDispersionRelation) {
  for (auto [mx, my] : std::vector<std::pair<int, int>>{{1, 0}, {2, 1}, {3, 0}}) {
    double predicted = 0, continuous = 0;
    const double omega = measured_omega(mx, my, predicted, continuous);
    RecordProperty("omega_" + std::to_string(mx) + std::to_string(my),
                   std::to_string(omega) + " predicted " + std::to_string(predicted));
    EXPECT_NEAR(omega / predicted, 1.0, 2e-4) << "mode (" << mx << "," << my << ")";
    // The test can tell the discrete relation from the continuous one.
    EXPECT_GT(std::abs(continuous / predicted - 1.0), 2e-2);
  }
}
