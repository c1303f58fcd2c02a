#pragma once
// Material loops carried by zero-mass tracers (docs/method.md section 4, paper section 4, eqs. 4.1 and 4.5).
// A ring of M tracers, sub-sampled every stride = M / M' points, gives the loop at M' points,
// so one simulation yields every resolution of a study.
#include <cstddef>
#include <vector>

#include "solver/core/config.hpp"
#include "solver/core/particles.hpp"
#include "solver/core/physics.hpp"

namespace kelvin {

// Place the rings' tracers (positions only) on their curves at the labels s_m: 2 pi m / M for a
// uniform ring, phi(2 pi m / M) for an adapted one (adapted.hpp, docs/method.md section 5.2);
// circle point m at angle s_m (the first on the +x axis), polyline point m at the arc-length
// fraction s_m / (2 pi) from the first vertex. Returns tracers with rings filled in and
// velocities zero.
Tracers make_tracers(const std::vector<RingSpec>& specs);

// The loop quadratures (docs/method.md section 5.1). Every tracer is an exact sample, at the
// label s_m = 2 pi m / M, of the continuous material loop X(s) (paper eq. 4.1), so the only
// error of C_M against the loop integral C = oint a . X_s ds, a = u + (f0/2) J X the absolute
// velocity, is the quadrature of a smooth periodic integrand over s (h = 2 pi / M):
//   central  : sum_m a_m . (X_m+1 - X_m-1) / 2                 error (h^2/6) oint a . X_sss ds: order 2
//   forward  : sum_m a_m . (X_m+1 - X_m)       (paper eq. 4.5)  error -(h/2) oint X_s . E X_s ds: order 1
//              (E the symmetric part of grad u; the rotation f0/2 J and the vorticity drop out)
//   fourth   : sum_m a_m . (8 (X_m+1 - X_m-1) - (X_m+2 - X_m-2)) / 12
//                                                               error -(h^4/30) oint a . X^(5) ds: order 4
//   spectral : h sum_m a_m . X_s(s_m), X_s the FFT derivative of the closed loop (Nyquist mode
//              zeroed); error: aliasing only, O(exp(-sigma M)) for an analytic loop with
//              sigma the half-width of its strip of analyticity in s, while M resolves it.
// The trapezoidal sum of a smooth periodic function is itself spectrally accurate, so each
// order is that of the derivative approximation alone. No rule uses s itself: each integrates
// in whatever parameter the stored points are uniform in, so for an adapted ring (tracer m at
// s = phi(theta_m), theta_m = 2 pi m / M, docs/method.md section 5.2) the same sums are the
// rules in theta for C = oint a . X_theta dtheta (= oint a . X_s ds), with the same orders: the
// map phi is entire, so a . X_theta is as smooth as a . X_s and the spectral sum stays spectral.
enum class Quadrature { central, forward, fourth, spectral };
inline constexpr Quadrature kQuadratures[] = {Quadrature::central, Quadrature::forward, Quadrature::fourth,
                                              Quadrature::spectral};
inline constexpr std::size_t kQuadratureCount = 4;
const char* quadrature_name(Quadrature q);  // "central", "forward", "fourth", "spectral"

// C_M by quadrature q over the sub-sampled points (indices cyclic). With with_rotation = false
// the (f0/2) J X term is dropped (negative control, docs/method.md section 7 item 3). Beside it,
// abs_sum S, defined so that gamma_{2M+4} S bounds the sum's floating-point error:
//   finite differences: S = sum_m |a_m| |D_m| with D_m the difference the rule multiplies a_m
//     by (Higham 2002, eq. 3.5 for a dot product of length 2M, plus the rounding of the
//     differences and of the absolute velocity);
//   spectral: S = h sum_m |a_m| |X_s(s_m)| + E / gamma_{2M+4}, with E = h ||a||_2 ||dX_s||_2 the
//     bound of the FFT's error: ||dX_s||_2 <= (M/2) 2 log2(M) eta ||X~||_2 (forward and inverse
//     transform, Higham 2002 Theorem 24.2, eta = (1 + 4 sqrt 2) eps, the multiplication by
//     i k <= M/2 amplifying it), X~ the periodic part of the loop.
// So abs_sum / |C| says how far round-off can move e_M. The loop is unwrapped for the
// spectral derivative: consecutive differences by the periodic box's minimum image
// (ph.min_image), the closing jump J = sum of those differences over the cycle (n L for a loop
// winding n times round the box, 0 otherwise) removed as the linear part J s / (2 pi), whose
// derivative J / (2 pi) is added back. The finite differences use the stored positions as
// they are (tracers are not wrapped, docs/method.md section 4).
struct CirculationSum {
  double value = 0;
  double abs_sum = 0;
};
CirculationSum circulation_sum(const Tracers& t, const Ring& ring, std::size_t M_sub, const Physics& ph, Quadrature q,
                               bool with_rotation = true);
// The central sum (the default quadrature) with f0 alone (no periodic unwrapping needed).
CirculationSum circulation_sum(const Tracers& t, const Ring& ring, std::size_t M_sub, double f0,
                               bool with_rotation = true);
double circulation(const Tracers& t, const Ring& ring, std::size_t M_sub, double f0, bool with_rotation = true);

struct LoopGeometry {
  double length = 0;       // sum of segment lengths
  double area = 0;         // signed shoelace area (counter-clockwise positive)
  double max_turning = 0;  // largest angle between consecutive segments [rad]
  double max_segment = 0;  // longest segment
};
LoopGeometry loop_geometry(const Tracers& t, const Ring& ring, std::size_t M_sub);

}  // namespace kelvin
