// Tracer rings, the circulation quadrature and loop-resolution geometry (docs/method.md section 4).
#include "solver/loops/loops.hpp"

#include <fftw3.h>

#include <cmath>
#include <complex>
#include <mutex>
#include <numbers>
#include <stdexcept>

#include "solver/hpm/fft.hpp"
#include "solver/loops/adapted.hpp"

namespace kelvin {

namespace {
// The labels s_m in [0, 2 pi) of a ring's tracers: 2 pi m / M (uniform) or phi(2 pi m / M)
// (adapted, docs/method.md section 5.2).
std::vector<double> ring_labels(const RingSpec& s) {
  if (s.adapted) return adapted_labels(LabelMap(s.density), s.M);
  std::vector<double> lab(s.M);
  for (std::size_t m = 0; m < s.M; ++m)
    lab[m] = 2 * std::numbers::pi * static_cast<double>(m) / static_cast<double>(s.M);
  return lab;
}

void place_circle(const RingSpec& s, const std::vector<double>& lab, Particles& p, std::size_t off) {
  for (std::size_t m = 0; m < s.M; ++m) {
    p.x[off + m] = s.centre[0] + s.radius * std::cos(lab[m]);
    p.y[off + m] = s.centre[1] + s.radius * std::sin(lab[m]);
  }
}

// s is 2 pi times the arc-length fraction from the first vertex.
void place_polyline(const RingSpec& s, const std::vector<double>& lab, Particles& p, std::size_t off) {
  const auto& v = s.points;
  const std::size_t nv = v.size();
  if (nv < 3) throw std::invalid_argument("a polyline ring needs at least 3 vertices");
  std::vector<double> cum(nv + 1, 0.0);
  for (std::size_t i = 0; i < nv; ++i) {
    const auto& a = v[i];
    const auto& b = v[(i + 1) % nv];
    cum[i + 1] = cum[i] + std::hypot(b[0] - a[0], b[1] - a[1]);
  }
  const double total = cum[nv];
  if (!(total > 0)) throw std::invalid_argument("a polyline ring has zero length");
  std::size_t seg = 0;
  for (std::size_t m = 0; m < s.M; ++m) {
    // Uniform: the arc length total m / M, evaluated (total m) / M as it always was, so uniform
    // polylines keep their bits; adapted: total times the label's fraction of 2 pi.
    const double target = s.adapted ? total * (lab[m] / (2 * std::numbers::pi))
                                    : total * static_cast<double>(m) / static_cast<double>(s.M);
    while (seg + 1 < nv && cum[seg + 1] <= target) ++seg;
    const auto& a = v[seg];
    const auto& b = v[(seg + 1) % nv];
    const double len = cum[seg + 1] - cum[seg];
    const double f = len > 0 ? (target - cum[seg]) / len : 0.0;
    p.x[off + m] = a[0] + f * (b[0] - a[0]);
    p.y[off + m] = a[1] + f * (b[1] - a[1]);
  }
}

std::size_t stride_of(const Ring& ring, std::size_t M_sub) {
  if (M_sub < 3 || M_sub > ring.M || ring.M % M_sub != 0)
    throw std::invalid_argument("loop resolution must divide the ring's tracer count and be >= 3");
  return ring.M / M_sub;
}
}  // namespace

Tracers make_tracers(const std::vector<RingSpec>& specs) {
  Tracers t;
  std::size_t total = 0;
  for (const auto& s : specs) total += s.M;
  t.p.resize(total, false);
  std::size_t off = 0;
  for (const auto& s : specs) {
    const std::vector<double> lab = ring_labels(s);
    if (s.shape == RingShape::circle)
      place_circle(s, lab, t.p, off);
    else
      place_polyline(s, lab, t.p, off);
    Ring r;
    r.offset = off;
    r.M = s.M;
    r.sample_M = s.sample_M.empty() ? std::vector<std::size_t>{s.M} : s.sample_M;
    t.rings.push_back(r);
    off += s.M;
  }
  return t;
}

const char* quadrature_name(Quadrature q) {
  switch (q) {
    case Quadrature::central: return "central";
    case Quadrature::forward: return "forward";
    case Quadrature::fourth: return "fourth";
    case Quadrature::spectral: return "spectral";
  }
  return "?";
}

namespace {

// Forward FFTs (unnormalised) of two complex sequences of length M. FFTW's planner is not
// thread-safe (its execution is); FFTW_ESTIMATE keeps the plan, and so the sums, the same from
// run to run.
void forward_fft2(std::vector<std::complex<double>>& a, std::vector<std::complex<double>>& b) {
  static std::mutex planner;
  const int n = static_cast<int>(a.size());
  std::vector<std::complex<double>> fa(a.size()), fb(b.size());
  fftw_plan plan;
  {
    std::lock_guard<std::mutex> lock(planner);
    plan = fftw_plan_dft_1d(n, reinterpret_cast<fftw_complex*>(a.data()), reinterpret_cast<fftw_complex*>(fa.data()),
                            FFTW_FORWARD, FFTW_ESTIMATE);
  }
  if (!plan) throw std::runtime_error("FFTW could not make a loop plan");
  fftw_execute(plan);
  fftw_execute_dft(plan, reinterpret_cast<fftw_complex*>(b.data()), reinterpret_cast<fftw_complex*>(fb.data()));
  a.swap(fa);
  b.swap(fb);
  std::lock_guard<std::mutex> lock(planner);
  fftw_destroy_plan(plan);
}

// The spectral sum (docs/method.md section 5.1). With z = x + i y and a = a_x + i a_y, the
// integrand is a . X_s = Re(conj(a) z_s). The loop is unwrapped (consecutive differences by the
// box's minimum image) and split into z = z~ + J s / (2 pi), J the closing jump, z~ periodic;
// z_s = D z~ + J / (2 pi) with D the spectral derivative (multiply mode k by i k, the Nyquist
// mode k = M/2 zeroed: it samples to (-1)^m and its derivative vanishes at every s_m). The
// trapezoidal sum h sum_m Re(conj(a_m) z_s(s_m)) is evaluated by the discrete Parseval identity
// sum_m conj(a_m) w_m = (1/M) sum_k conj(a^_k) w^_k, unnormalised transforms:
//   C = (2 pi / M^2) sum_k Re(conj(a^_k) i k z~^_k) + Re(conj(a^_0) J) / M,
// the same number as the physical-space sum in exact arithmetic, but its rounding is not
// amplified by the high wavenumbers: an FFT error da^ (||da^||_2 <= log2(M) eta ||a^||_2,
// Higham 2002 Theorem 24.2, eta = (1 + 4 sqrt 2) eps) meets k z~^_k, which decays with the
// loop's smoothness, and dz~^ meets k a^_k. So, with Parseval (||k z~^||_2 = sqrt(M) ||D z~||_2):
//   |dC| <= h log2(M) eta (||a||_2 ||z_s||_2 + ||D a||_2 ||z~||_2)        (FFT rounding)
//         + gamma_{2M+4} h ||a||_2 ||z_s||_2                              (the sum over k)
// and abs_sum S = h ||a||_2 ||z_s||_2 + (FFT term) / gamma_{2M+4}, S >= h sum_m |a_m| |z_s,m|
// by Cauchy-Schwarz, so gamma_{2M+4} S bounds |dC| like the finite-difference sums' S.
CirculationSum spectral_sum(const std::vector<std::complex<double>>& a_in, const std::vector<double>& x,
                            const std::vector<double>& y, const Physics& ph) {
  const std::size_t M = x.size();
  const double Md = static_cast<double>(M), two_pi = 2 * std::numbers::pi, h = two_pi / Md;
  std::vector<std::complex<double>> z(M), a = a_in;
  double ux = x[0], uy = y[0];
  for (std::size_t m = 0; m < M; ++m) {
    z[m] = {ux, uy};
    const std::size_t n = (m + 1) % M;
    ux += ph.min_image(x[n] - x[m]);
    uy += ph.min_image(y[n] - y[m]);
  }
  const std::complex<double> J{ux - x[0], uy - y[0]};
  double zt2 = 0;
  for (std::size_t m = 0; m < M; ++m) {
    z[m] -= J * (static_cast<double>(m) / Md);
    zt2 += std::norm(z[m]);
  }
  forward_fft2(a, z);
  const int n = static_cast<int>(M);
  double sum = 0, a2 = 0, zs2 = 0, da2 = 0;
  for (int i = 0; i < n; ++i) {
    const double k = derivative_wavenumber(i, n, two_pi);  // s in [0, 2 pi): the signed mode, 0 at Nyquist
    std::complex<double> dz = std::complex<double>(0, k) * z[i];
    if (i == 0) dz += J * (Md / two_pi);  // transform of the constant J / (2 pi)
    sum += (std::conj(a[i]) * dz).real();
    a2 += std::norm(a[i]);
    zs2 += std::norm(dz);
    da2 += k * k * std::norm(a[i]);
  }
  // Parseval: ||w||_2 = ||w^||_2 / sqrt(M).
  const double a_n = std::sqrt(a2 / Md), zs_n = std::sqrt(zs2 / Md), da_n = std::sqrt(da2 / Md);
  const double eps = 0x1p-53, eta = (1 + 4 * std::numbers::sqrt2) * eps;
  const double gamma = (2 * Md + 4) * eps / (1 - (2 * Md + 4) * eps);
  const double fft = h * std::log2(Md) * eta * (a_n * zs_n + da_n * std::sqrt(zt2));
  return {(two_pi / (Md * Md)) * sum, h * a_n * zs_n + fft / gamma};
}

}  // namespace

CirculationSum circulation_sum(const Tracers& t, const Ring& ring, std::size_t M_sub, const Physics& ph, Quadrature q,
                               bool with_rotation) {
  const std::size_t st = stride_of(ring, M_sub);
  const double half_f0 = with_rotation ? 0.5 * ph.f0 : 0.0;
  const auto& P = t.p;
  auto idx = [&](std::size_t m) { return ring.offset + (m % M_sub) * st; };
  // absolute velocity a = u + (f0/2) J X, J X = (-y, x)
  auto ax = [&](std::size_t i) { return P.u[i] - half_f0 * P.y[i]; };
  auto ay = [&](std::size_t i) { return P.v[i] + half_f0 * P.x[i]; };
  double sum = 0, abs_sum = 0;
  if (q == Quadrature::spectral) {
    std::vector<std::complex<double>> av(M_sub);
    std::vector<double> x(M_sub), y(M_sub);
    for (std::size_t m = 0; m < M_sub; ++m) {
      const std::size_t i = idx(m);
      av[m] = {ax(i), ay(i)};
      x[m] = P.x[i], y[m] = P.y[i];
    }
    return spectral_sum(av, x, y, ph);
  }
  const double w = q == Quadrature::central ? 0.5 : q == Quadrature::fourth ? 1.0 / 12 : 1.0;
  for (std::size_t m = 0; m < M_sub; ++m) {
    const std::size_t i = idx(m), ip = idx(m + 1), im = idx(m + M_sub - 1);
    double dx = 0, dy = 0;
    switch (q) {
      case Quadrature::central: dx = P.x[ip] - P.x[im], dy = P.y[ip] - P.y[im]; break;
      case Quadrature::forward: dx = P.x[ip] - P.x[i], dy = P.y[ip] - P.y[i]; break;
      case Quadrature::fourth: {
        const std::size_t ipp = idx(m + 2), imm = idx(m + M_sub - 2);
        dx = 8 * (P.x[ip] - P.x[im]) - (P.x[ipp] - P.x[imm]);
        dy = 8 * (P.y[ip] - P.y[im]) - (P.y[ipp] - P.y[imm]);
        break;
      }
      case Quadrature::spectral: break;
    }
    const double a_x = ax(i), a_y = ay(i);
    sum += a_x * dx + a_y * dy;
    abs_sum += std::hypot(a_x, a_y) * std::hypot(dx, dy);
  }
  return {w * sum, w * abs_sum};
}

CirculationSum circulation_sum(const Tracers& t, const Ring& ring, std::size_t M_sub, double f0, bool with_rotation) {
  Physics ph;
  ph.f0 = f0;
  ph.periodic = false;
  return circulation_sum(t, ring, M_sub, ph, Quadrature::central, with_rotation);
}

double circulation(const Tracers& t, const Ring& ring, std::size_t M_sub, double f0, bool with_rotation) {
  return circulation_sum(t, ring, M_sub, f0, with_rotation).value;
}

LoopGeometry loop_geometry(const Tracers& t, const Ring& ring, std::size_t M_sub) {
  const std::size_t st = stride_of(ring, M_sub);
  const auto& P = t.p;
  auto idx = [&](std::size_t m) { return ring.offset + (m % M_sub) * st; };
  LoopGeometry g;
  double area2 = 0;
  for (std::size_t m = 0; m < M_sub; ++m) {
    const std::size_t i = idx(m), ip = idx(m + 1), im = idx(m + M_sub - 1);
    const double sx = P.x[ip] - P.x[i], sy = P.y[ip] - P.y[i];  // segment m
    const double qx = P.x[i] - P.x[im], qy = P.y[i] - P.y[im];  // segment m - 1
    const double len = std::hypot(sx, sy);
    g.length += len;
    g.max_segment = std::max(g.max_segment, len);
    area2 += P.x[i] * P.y[ip] - P.x[ip] * P.y[i];
    const double turn = std::abs(std::atan2(qx * sy - qy * sx, qx * sx + qy * sy));
    g.max_turning = std::max(g.max_turning, turn);
  }
  g.area = 0.5 * area2;
  return g;
}

}  // namespace kelvin
