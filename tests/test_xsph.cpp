// XSPH (solver/sph/xsph.hpp, docs/method.md section 2.1) and the SPH particle-noise energy:
//   (a) SphModel::mean_velocity is u-bar of eq. 3.4: a uniform velocity is reproduced (partition
//       of unity), and the cell-list gather agrees with the brute-force pair loop;
//   (b) the midpoint drift of R with eps = 0 installed is the inertial circle of plain R to
//       round-off, and its one-step error is third order in tau (the rule is second order); a tracer
//       started on a particle stays on it when it moves like the particles, not under eq. 4.1;
//   (c) a run with eps > 0: the loop of tracers that follow eq. 4.1 still converges to zero in M,
//       the loop that moves like the particles converges to a non-zero limit (its circulation is
//       not conserved), and the energy error grows;
//   (d) the SPH noise energy is zero for a uniform velocity and equals its brute-force value;
//   (e) bad values of sph.xsph_eps are refused, naming the key;
//   (f) the xsph study at smoke size: every gate verdict as its recipe expects.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <vector>

#include "io/config_io.hpp"
#include "solver/diagnostics/diagnostics.hpp"
#include "solver/sph/sph_model.hpp"
#include "solver/sph/xsph.hpp"
#include "study_support.hpp"
#include "tests/test_support.hpp"

namespace {

using namespace kelvin;
using kelvin::testing::Sim;

RunConfig sph_two_vortex(int n_side = 32) {
  RunConfig c = kelvin::testing::small_sph_two_vortex(n_side);
  c.pv = false;
  return c;
}

// A jittered lattice with varied masses and velocity u = (a + b y, c - b x) + noise.
Particles jittered(const RunConfig& c, unsigned seed, double noise) {
  Particles p = make_lattice(c);
  std::mt19937 g(seed);
  std::uniform_real_distribution<double> d(-0.3, 0.3);
  const double dp = c.physics.L / c.n_side;
  for (std::size_t k = 0; k < p.size(); ++k) {
    p.x[k] += d(g) * dp;
    p.y[k] += d(g) * dp;
    p.m[k] *= 1.0 + d(g);
    p.u[k] = 0.3 + 0.2 * p.y[k] + noise * d(g);
    p.v[k] = -0.1 - 0.2 * p.x[k] + noise * d(g);
  }
  return p;
}

TEST(XsphMeanVelocity, UniformVelocityIsReproduced) {
  const RunConfig c = sph_two_vortex();
  Particles p = jittered(c, 1, 0.0);
  std::fill(p.u.begin(), p.u.end(), 0.7);
  std::fill(p.v.begin(), p.v.end(), -1.3);
  SphModel m(c.physics, c.sph, c.physics.L / c.n_side);
  m.update(p);
  std::vector<double> qx = p.x, qy = p.y;  // the particles themselves, then points between them
  for (int i = 0; i < 50; ++i) {
    qx.push_back(-3.0 + 0.12 * i);
    qy.push_back(2.9 - 0.11 * i);
  }
  std::vector<double> ub(qx.size()), vb(qx.size());
  m.mean_velocity(p.u, p.v, qx, qy, ub, vb);
  double worst = 0;
  for (std::size_t k = 0; k < qx.size(); ++k) worst = std::max({worst, std::abs(ub[k] - 0.7), std::abs(vb[k] + 1.3)});
  // sum_l rho_l = 1 (eq. 3.3) up to the rounding of two sums of ~30 terms and one division.
  EXPECT_LT(worst, 1e-14);
}

TEST(XsphMeanVelocity, GatherAgreesWithBruteForce) {
  const RunConfig c = sph_two_vortex();
  const Particles p = jittered(c, 2, 0.5);
  SphModel fast(c.physics, c.sph, c.physics.L / c.n_side);
  SphModel brute(c.physics, c.sph, c.physics.L / c.n_side, true);
  fast.update(p);
  brute.update(p);
  std::vector<double> qx = p.x, qy = p.y;
  qx.push_back(3.1);  // near the box edge: minimum images
  qy.push_back(-3.1);
  std::vector<double> u1(qx.size()), v1(qx.size()), u2(qx.size()), v2(qx.size());
  fast.mean_velocity(p.u, p.v, qx, qy, u1, v1);
  brute.mean_velocity(p.u, p.v, qx, qy, u2, v2);
  double worst = 0, scale = 0;
  for (std::size_t k = 0; k < qx.size(); ++k) {
    worst = std::max({worst, std::abs(u1[k] - u2[k]), std::abs(v1[k] - v2[k])});
    scale = std::max({scale, std::abs(u2[k]), std::abs(v2[k])});
  }
  ASSERT_GT(scale, 0.1);
  EXPECT_LT(worst, 1e-13 * scale);
}

// One R(tau) with the given drift velocity on the reference case's SPH particles and tracers.
Particles one_drift(const RunConfig& c, double tau, double eps, bool install, Particles* tracers = nullptr) {
  Sim sim(c);
  XsphDrift xs(c.physics, c.sph, c.physics.L / c.n_side, eps);
  if (install) sim.sys->drift_velocity = &xs;
  drift_rotate(*sim.sys, tau);
  if (tracers) *tracers = sim.tr.p;
  return sim.p;
}

// With eps = 0 the drift velocity is u itself: the midpoint rule must give the inertial circle
// X + (I - Q) J^-1 u / f0 of plain R (its W(X_h, u_h) turned back by Q(tau/2)^-1 is u_0 again).
TEST(XsphDrift, EpsZeroIsTheInertialCircle) {
  const RunConfig c = sph_two_vortex();
  const double tau = 0.05;  // f0 tau = 0.31: the rotation matters
  Particles tp, tq;
  const Particles plain = one_drift(c, tau, 0.0, false, &tp);
  const Particles mid = one_drift(c, tau, 0.0, true, &tq);
  double dx = 0, du = 0;
  for (std::size_t k = 0; k < plain.size(); ++k) {
    dx = std::max(dx, std::abs(c.physics.min_image(plain.x[k] - mid.x[k])) +
                          std::abs(c.physics.min_image(plain.y[k] - mid.y[k])));
    du = std::max({du, std::abs(plain.u[k] - mid.u[k]), std::abs(plain.v[k] - mid.v[k])});
  }
  for (std::size_t k = 0; k < tp.size(); ++k)
    dx = std::max(dx, std::abs(tp.x[k] - tq.x[k]) + std::abs(tp.y[k] - tq.y[k]));
  std::printf("[ measured ] eps = 0 midpoint drift against plain R: positions %.2e, velocities %.2e\n", dx, du);
  EXPECT_LT(dx, 1e-14);
  EXPECT_LT(du, 1e-15);  // u turns by the same Q in both (the SIMD kernel fuses multiply-adds)
}

// One step of the midpoint drift against a fine reference (the same drift in 256 sub-steps):
// the local error of a second-order rule is O(tau^3), a ratio of 8 per halving.
TEST(XsphDrift, MidpointRuleIsSecondOrder) {
  RunConfig c = sph_two_vortex();
  const double eps = 0.5;
  auto drift_in = [&](double tau, int sub) {
    Sim sim(c);
    XsphDrift xs(c.physics, c.sph, c.physics.L / c.n_side, eps);
    sim.sys->drift_velocity = &xs;
    for (int i = 0; i < sub; ++i) drift_rotate(*sim.sys, tau / sub);
    return sim.p;
  };
  std::vector<double> err;
  for (double tau : {0.04, 0.02, 0.01}) {
    const Particles a = drift_in(tau, 1), ref = drift_in(tau, 256);
    double e = 0;
    for (std::size_t k = 0; k < a.size(); ++k)
      e = std::max(e, std::hypot(c.physics.min_image(a.x[k] - ref.x[k]), c.physics.min_image(a.y[k] - ref.y[k])));
    err.push_back(e);
  }
  std::printf("[ measured ] one-step drift errors %.3e %.3e %.3e, ratios %.2f %.2f\n", err[0], err[1], err[2],
              err[0] / err[1], err[1] / err[2]);
  for (int i = 0; i < 2; ++i) {
    EXPECT_GT(err[i] / err[i + 1], 6.0);  // 8 for O(tau^3); a first-order rule gives 4
    EXPECT_LT(err[i] / err[i + 1], 10.0);
  }
}

// A tracer started on a particle with its velocity: with sph.xsph_loop = "momentum" it moves like the
// particle (the same drift velocity, its force by the gather instead of the pair sweep: round-off,
// amplified at the particle-scale rate as in plain SPH, StaysOnParticle in test_sph_circulation.cpp);
// with "interpolated" (eq. 4.1) it leaves the particle from the first step by eps (u-bar - u) dt.
TEST(XsphDrift, ParticlesLoopTracerStaysOnItsParticle) {
  RunConfig c = sph_two_vortex(64);
  c.rings.clear();
  for (const bool with_particles : {true, false}) {
    Sim sim(c);
    XsphDrift xs(c.physics, c.sph, c.physics.L / c.n_side, 0.5);
    const std::vector<std::size_t> on = {0, 517, 1111, 2080, 3001, 4000};
    Particles& t = sim.tr.p;
    t.resize(on.size(), false);
    for (std::size_t i = 0; i < on.size(); ++i) {
      t.x[i] = sim.p.x[on[i]];
      t.y[i] = sim.p.y[on[i]];
      t.u[i] = sim.p.u[on[i]];
      t.v[i] = sim.p.v[on[i]];
    }
    sim.sys = std::make_unique<System>(c.physics, *sim.model, sim.p, sim.tr, c.controls);
    sim.sys->drift_velocity = &xs;
    sim.sys->drift_tracers = with_particles;
    sim.steps(find_integrator("strang"), c.dt, 40);  // t = 0.1
    double d = 0;
    for (std::size_t i = 0; i < on.size(); ++i)
      d = std::max(d, std::hypot(c.physics.min_image(t.x[i] - sim.p.x[on[i]]),
                                 c.physics.min_image(t.y[i] - sim.p.y[on[i]])));
    std::printf("[ measured ] eps 0.5, tracers %s: largest tracer-particle distance at t = 0.1: %.2e\n",
                with_particles ? "like the particles" : "by eq. 4.1", d);
    if (with_particles)
      EXPECT_LT(d, 1e-11);  // plain SPH: 2.3e-13 at t = 0.25 from a round-off seed
    else
      EXPECT_GT(d, 1e-7);
  }
}

// e_M at the finest three loop resolutions of ring 0 at the last output time.
std::vector<double> finest_errors(const RunRecord& r) {
  std::vector<double> e;
  for (const auto& row : r.circulation)
    if (row.t == r.circulation.back().t && row.ring == 0) e.push_back(row.rel_error);
  return {e.end() - 3, e.end()};
}

TEST(XsphRun, OnlyTheEq41LoopKeepsItsCirculation) {
  RunConfig c = sph_two_vortex(64);
  c.rings[0].M = 12800;
  c.rings[0].sample_M = {3200, 6400, 12800};
  c.output_times = {0.04};
  double energy_plain = 0;
  for (const XsphLoop loop : {XsphLoop::interpolated, XsphLoop::momentum, XsphLoop::drift}) {
    for (const double eps : {0.0, 0.5}) {
      c.sph.xsph_eps = eps;
      c.sph.xsph_loop = loop;
      const RunRecord r = run_case(c);
      ASSERT_TRUE(r.complete) << r.failure;
      const std::vector<double> e = finest_errors(r);
      std::printf("[ measured ] eps %.2f loop %d: e_M = %.3e %.3e %.3e; energy error %.3e\n", eps,
                  static_cast<int>(loop), e[0], e[1], e[2], r.max_energy_rel_error);
      if (eps == 0.0) {
        energy_plain = r.max_energy_rel_error;
      } else {
        EXPECT_GT(r.max_energy_rel_error, 10 * energy_plain);  // not Hamiltonian
      }
      if (eps == 0.0 || loop == XsphLoop::interpolated) {
        // second order towards 0: each halving of h = 1/M divides e_M by about 4
        EXPECT_GT(e[0] / e[1], 3.5);
        EXPECT_GT(e[1] / e[2], 3.5);
      } else {
        // a non-zero limit: the finest two agree to within 1% and are far above the quadrature error
        EXPECT_LT(std::abs(e[2] - e[1]), 0.01 * std::abs(e[2]));
        EXPECT_GT(std::abs(e[2]), 1e-6);
      }
    }
  }
}

TEST(SphNoise, ZeroForUniformVelocityAndEqualToBruteForce) {
  const RunConfig c = sph_two_vortex();
  Particles p = jittered(c, 3, 0.5);
  SphModel fast(c.physics, c.sph, c.physics.L / c.n_side);
  SphModel brute(c.physics, c.sph, c.physics.L / c.n_side, true);
  fast.update(p);
  brute.update(p);
  const double e_fast = sph_particle_noise_energy(p, fast), e_brute = sph_particle_noise_energy(p, brute);
  double kinetic = 0;
  for (std::size_t k = 0; k < p.size(); ++k) kinetic += 0.5 * p.m[k] * (p.u[k] * p.u[k] + p.v[k] * p.v[k]);
  std::printf("[ measured ] noisy field: E_noise %.6e (brute force %.6e), kinetic %.6e\n", e_fast, e_brute, kinetic);
  EXPECT_GT(e_fast, 1e-3 * kinetic);
  EXPECT_LT(std::abs(e_fast - e_brute), 1e-12 * e_brute);
  std::fill(p.u.begin(), p.u.end(), 0.7);
  std::fill(p.v.begin(), p.v.end(), -1.3);
  EXPECT_LT(sph_particle_noise_energy(p, fast), 1e-26 * kinetic);
}

TEST(XsphConfig, BadValuesAreRefusedNamingTheKey) {
  const auto file = std::filesystem::path(KELVIN_SOURCE_DIR) / "studies" / "two_vortex.toml";
  auto message = [&](const std::vector<std::string>& set) -> std::string {
    try {
      load_config(file, set);
    } catch (const std::exception& e) {
      return e.what();
    }
    return "";
  };
  for (const char* bad : {"sph.xsph_eps=1.5", "sph.xsph_eps=-0.1"})
    EXPECT_NE(message({"method.name=sph", "time.dt=0.0025", bad}).find("sph.xsph_eps"), std::string::npos) << bad;
  EXPECT_NE(message({"sph.xsph_eps=0.5"}).find("sph.xsph_eps"), std::string::npos);  // HPM
  EXPECT_NE(message({"method.name=sph", "time.dt=0.0025", "time.integrator=rk4", "sph.xsph_eps=0.5"}).find("rk4"),
            std::string::npos);
  EXPECT_EQ(message({"method.name=sph", "time.dt=0.0025", "sph.xsph_eps=1", "sph.xsph_loop=drift"}), "");
}

}  // namespace

// The xsph study at smoke size (64^2 particles, M = 800 ... 12800, t = 0.01 and 0.02): every gate
// verdict as the recipe expects, i.e. the eq. 4.1 loop passes order and defect at every eps, and the
// particles' loops (momentum and drift) fail the defect check at every eps > 0.
TEST(XsphSmoke, EveryGateVerdictAsExpected) {
  const kelvin::study::StudyResult r = kelvin::testing::run_smoke_study("xsph");
  EXPECT_TRUE(r.gate_ok());
  ASSERT_EQ(r.gate.size(), 10u);
  for (const auto& g : r.gate) {
    const bool particles_loop = g.variant.find("momentum") != std::string::npos || g.variant.find("drift") != std::string::npos;
    EXPECT_EQ(g.passed, !particles_loop) << g.variant << ": " << g.detail;
  }
}
