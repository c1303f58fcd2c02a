// The paper's SPH circulation claims (section 4, docs/method.md section 4) at the level of the
// solver's building blocks:
//   (a) the tracers' initial velocity: "smooth" is the analytic balanced field (c0/f0) J grad h0,
//       "model" the model's own (c0/f0) J grad hbar, "automatic" smooth for SPH and model for HPM;
//       grad eta of VortexDepth agrees with finite differences of eta;
//   (b) a tracer started on a massive particle with its velocity stays on it (HPM to round-off;
//       SPH: see the test's comment for why the two separate and what that measures).
//   (c) Monaghan's artificial viscosity: pair terms antisymmetric (momentum kept), kinetic energy
//       never gained, nothing for a uniform translation, a tracer on a particle feels its particle's
//       acceleration, and an HPM case with viscosity is refused; a viscous run loses energy at every step.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <vector>

#include "io/config_io.hpp"
#include "solver/initial/initial.hpp"
#include "solver/sph/sph_model.hpp"
#include <random>
#include <stdexcept>
#include "tests/test_support.hpp"

namespace {

using namespace kelvin;
using kelvin::testing::Sim;

RunConfig sph_two_vortex(int n_side = 64) { return kelvin::testing::small_sph_two_vortex(n_side); }

TEST(TracerVelocity, GradEtaMatchesFiniteDifferences) {
  const RunConfig c = sph_two_vortex();
  const VortexDepth vd(c.physics, c.initial);
  const double h = 1e-5;
  double worst = 0, scale = 0;
  for (double x : {-2.5, -0.8, -0.3, 0.4, 1.1, 2.9})
    for (double y : {-3.0, -0.5, 0.0, 0.7, 2.2}) {
      double gx = 0, gy = 0;
      vd.grad_eta(x, y, gx, gy);
      const double fx = (vd.eta(x + h, y) - vd.eta(x - h, y)) / (2 * h);
      const double fy = (vd.eta(x, y + h) - vd.eta(x, y - h)) / (2 * h);
      worst = std::max({worst, std::abs(gx - fx), std::abs(gy - fy)});
      scale = std::max({scale, std::abs(fx), std::abs(fy)});
    }
  ASSERT_GT(scale, 1e-2);  // the points see the vortices
  // Central differences: O(h^2 |eta'''|) ~ 1e-10 with |eta'''| ~ 1; round-off eps |eta| / h ~ 1e-12.
  EXPECT_LT(worst, 1e-8 * scale);
}

// The tracers' velocities under each option, against the two fields computed here directly.
TEST(TracerVelocity, OptionsSelectTheField) {
  for (MethodKind m : {MethodKind::sph, MethodKind::hpm}) {
    RunConfig c = sph_two_vortex();
    c.method = m;
    const double s = c.physics.c0 / c.physics.f0;
    const VortexDepth vd(c.physics, c.initial);
    for (TracerVelocity tv : {TracerVelocity::automatic, TracerVelocity::model, TracerVelocity::smooth}) {
      c.initial.tracer_velocity = tv;
      Sim sim(c);
      const Particles& t = sim.tr.p;
      std::vector<double> gx(t.size()), gy(t.size());
      sim.model->gradient(t.x, t.y, gx, gy);
      const bool smooth = tv == TracerVelocity::smooth || (tv == TracerVelocity::automatic && m == MethodKind::sph);
      EXPECT_EQ(tracer_velocity_is_smooth(c), smooth);
      double d_model = 0, d_smooth = 0, vmax = 0;
      for (std::size_t k = 0; k < t.size(); ++k) {
        double ax = 0, ay = 0;
        vd.grad_eta(t.x[k], t.y[k], ax, ay);
        d_model = std::max(d_model, std::hypot(t.u[k] + s * gy[k], t.v[k] - s * gx[k]));
        d_smooth = std::max(d_smooth, std::hypot(t.u[k] + s * ay, t.v[k] - s * ax));
        vmax = std::max(vmax, std::hypot(t.u[k], t.v[k]));
      }
      ASSERT_GT(vmax, 0.1);
      if (smooth) {
        EXPECT_LT(d_smooth, 1e-13 * vmax);
        EXPECT_GT(d_model, 1e-6 * vmax);  // the model's field is a different one
      } else {
        EXPECT_LT(d_model, 1e-13 * vmax);
        EXPECT_GT(d_smooth, 1e-6 * vmax);
      }
    }
  }
}

// Tracers k = 0.. sit on massive particles `on` with their velocities; tracers k = n_on.. on the
// same particles displaced by `delta` in x (twins), velocities as their particles'. Returns, per
// block of `every` steps, the largest tracer-particle distance (minimum image: the particles are
// folded into the box, the tracers are not) and the largest twin-particle distance.
struct Separation {
  std::vector<double> t, on, twin;
};
Separation follow_particles(const RunConfig& c, long steps, long every, double delta) {
  Sim sim(c);
  const std::vector<std::size_t> on = {0, 517, 1111, 2080, 3001, 4000};
  const std::size_t n_on = on.size();
  Particles& t = sim.tr.p;
  t.resize(2 * n_on, false);
  sim.tr.rings.clear();
  for (std::size_t i = 0; i < n_on; ++i)
    for (std::size_t b = 0; b < 2; ++b) {
      const std::size_t k = b * n_on + i;
      t.x[k] = sim.p.x[on[i]] + (b == 1 ? delta : 0.0);
      t.y[k] = sim.p.y[on[i]];
      t.u[k] = sim.p.u[on[i]];
      t.v[k] = sim.p.v[on[i]];
    }
  sim.sys = std::make_unique<System>(c.physics, *sim.model, sim.p, sim.tr, c.controls);
  const IntegratorInfo& it = find_integrator(c.integrator);
  Separation out;
  for (long s = 0; s < steps; s += every) {
    sim.steps(it, c.dt, every);
    double d_on = 0, d_twin = 0;
    for (std::size_t i = 0; i < n_on; ++i)
      for (std::size_t b = 0; b < 2; ++b) {
        const double dx = c.physics.min_image(t.x[b * n_on + i] - sim.p.x[on[i]]);
        const double dy = c.physics.min_image(t.y[b * n_on + i] - sim.p.y[on[i]]);
        (b == 0 ? d_on : d_twin) = std::max(b == 0 ? d_on : d_twin, std::hypot(dx, dy));
      }
    out.t.push_back((s + every) * c.dt);
    out.on.push_back(d_on);
    out.twin.push_back(d_twin);
  }
  return out;
}

// HPM: the tracer's force is the same interpolation of the same grid field at the same point
// as its particle's, so it stays on it to round-off (the paper's section 4: a particle of the
// loop is a tracer of its own velocity field).
TEST(StaysOnParticle, HpmToRoundOff) {
  RunConfig c = kelvin::testing::small_two_vortex(64, 16);
  const Separation s = follow_particles(c, 200, 20, 1e-9);  // one revolution
  for (std::size_t i = 0; i < s.t.size(); ++i)
    std::printf("[ measured ] hpm t = %.2f  tracer-particle %.2e  twin (1e-9) %.2e\n", s.t[i], s.on[i], s.twin[i]);
  EXPECT_LT(*std::max_element(s.on.begin(), s.on.end()), 1e-12);
}

// SPH: the tracer on a particle leaves it, and this is not a defect of the tracer update. The
// particle's force comes from the symmetric pair sweep and the tracer's from the gather at a point
// (solver/sph/sph_model.hpp), which sum the same pair terms in a different order: their forces
// differ by round-off (~1e-16 relative), the same seed as any two trajectories 1e-16 apart. SPH
// particle trajectories have a particle-scale instability (the depth ripple between particles):
// nearby trajectories separate at a rate lambda (measured here for Wendland C2, hs = 1.3 dp,
// 64^2 particles: a 1e-9 twin separates by 6.8e-8 at t = 0.125, 9.3e-6 at 0.25, 1.3e-3 at 0.375,
// lambda ~ 40 per time unit). The tracer-particle distance grows at the same rate from ~1e-15
// (2.3e-13 at t = 0.25, 3.5e-11 at 0.375, 5.3e-9 at 0.5): its ratio to the twin's distance stays
// ~1e-7 = (round-off seed) / 1e-9 while both are small. A defect (a force on the tracer that
// differs from its particle's by more than round-off) would instead give a distance of at least
// that force error times dt^2 from the first step, which the ratio bound catches.
TEST(StaysOnParticle, SphSeparatesOnlyByAmplifiedRoundOff) {
  RunConfig c = sph_two_vortex(64);
  c.sph.kernel = SphKernelKind::wendland_c2;
  const double delta = 1e-9;
  const Separation s = follow_particles(c, 160, 10, delta);
  double worst_ratio = 0;
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    std::printf("[ measured ] sph wendland_c2 t = %.3f  tracer-particle %.2e  twin (1e-9) %.2e\n", s.t[i], s.on[i],
                s.twin[i]);
    if (s.twin[i] < 1e-2) worst_ratio = std::max(worst_ratio, s.on[i] / s.twin[i]);
  }
  std::printf("[ measured ] largest tracer-particle / twin distance in the linear regime: %.2e\n", worst_ratio);
  // The unstable regime is reached: the twin has separated by a factor above 1e4.
  EXPECT_GT(s.twin.back(), 1e4 * delta);
  // The tracer left its particle only as a round-off seed does: eps / delta ~ 1e-7 (with a factor
  // 100 of room for the growth of the seed over the first steps).
  EXPECT_LT(worst_ratio, 1e-5);
  // And it did leave it (the two evaluation paths are not bitwise equal; if they ever become so,
  // this test's explanation must be revisited, not the bound loosened).
  EXPECT_GT(s.on.back(), 0.0);
}

// The viscous accelerations of the massive particles (as points) and of tracers placed on some of
// them, for the balanced vortices plus a random velocity perturbation (so that many pairs approach).
struct ViscousCase {
  RunConfig c = sph_two_vortex(32);
  std::unique_ptr<Sim> sim;
  std::vector<double> h, ax, ay;
  void compute(double alpha, double beta, double shift_u = 0.0) {
    sim = std::make_unique<Sim>(c);
    Particles& p = sim->p;
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> d(-0.3, 0.3);
    for (std::size_t k = 0; k < p.size(); ++k) {
      p.u[k] += d(rng) + shift_u;
      p.v[k] += d(rng);
    }
    sim->model->update(p);
    h.resize(p.size());
    ax.resize(p.size());
    ay.resize(p.size());
    const auto& m = dynamic_cast<const SphModel&>(*sim->model);
    m.depth(p.x, p.y, h);
    m.viscous_acceleration(alpha, beta, p.u, p.v, h, p.x, p.y, p.u, p.v, h, ax, ay);
  }
};

TEST(Viscosity, MomentumKeptAndEnergyNeverGained) {
  ViscousCase vc;
  vc.compute(1.0, 2.0);
  const Particles& p = vc.sim->p;
  double px = 0, py = 0, scale = 0, power = 0, pscale = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    px += p.m[k] * vc.ax[k];
    py += p.m[k] * vc.ay[k];
    scale += p.m[k] * std::hypot(vc.ax[k], vc.ay[k]);
    power += p.m[k] * (p.u[k] * vc.ax[k] + p.v[k] * vc.ay[k]);
    pscale += p.m[k] * std::hypot(p.u[k], p.v[k]) * std::hypot(vc.ax[k], vc.ay[k]);
  }
  std::printf("[ measured ] |sum m a| / sum m |a| = %.2e, dK/dt / sum m |u| |a| = %.3f\n", std::hypot(px, py) / scale,
              power / pscale);
  ASSERT_GT(scale, 0.0);
  EXPECT_LT(std::hypot(px, py), 1e-13 * scale);  // Pi_ij = Pi_ji: each pair's terms cancel up to rounding
  EXPECT_LT(power, 0.0);                         // sum_i m_i u_i . a_i = (1/2) sum m m Pi u_ij . grad W <= 0
}

TEST(Viscosity, NoneForAUniformTranslation) {
  // Only velocity differences enter: adding 0.7 to every u changes nothing (to rounding of u_i - U_j).
  ViscousCase a, b;
  a.compute(1.0, 2.0);
  b.compute(1.0, 2.0, 0.7);
  double d = 0, s = 0;
  for (std::size_t k = 0; k < a.ax.size(); ++k) {
    d = std::max({d, std::abs(a.ax[k] - b.ax[k]), std::abs(a.ay[k] - b.ay[k])});
    s = std::max({s, std::abs(a.ax[k]), std::abs(a.ay[k])});
  }
  EXPECT_LT(d, 1e-11 * s);
}

TEST(Viscosity, TracerOnAParticleFeelsItsAcceleration) {
  ViscousCase vc;
  vc.compute(1.0, 2.0);
  const Particles& p = vc.sim->p;
  const auto& m = dynamic_cast<const SphModel&>(*vc.sim->model);
  const std::vector<std::size_t> on = {3, 100, 517, 1000};
  std::vector<double> x, y, u, v, h(on.size()), ax(on.size()), ay(on.size());
  for (std::size_t k : on) {
    x.push_back(p.x[k] + 2 * vc.c.physics.L);  // unwrapped, as tracers are
    y.push_back(p.y[k] - vc.c.physics.L);
    u.push_back(p.u[k]);
    v.push_back(p.v[k]);
  }
  m.depth(x, y, h);
  m.viscous_acceleration(1.0, 2.0, p.u, p.v, vc.h, x, y, u, v, h, ax, ay);
  for (std::size_t i = 0; i < on.size(); ++i) {
    const double s = std::hypot(vc.ax[on[i]], vc.ay[on[i]]);
    ASSERT_GT(s, 0.0);
    EXPECT_LT(std::hypot(ax[i] - vc.ax[on[i]], ay[i] - vc.ay[on[i]]), 1e-12 * s) << "particle " << on[i];
  }
}

// A whole run with viscosity (the V(dt/2) Phi(dt) V(dt/2) step of solver/run/run.cpp): the energy
// falls at every step, while the inviscid run's energy oscillates (the bounded error of the
// symplectic step), so the check sees the viscous kicks, not the integrator.
TEST(Viscosity, EnergyFallsAtEveryStepOfARun) {
  for (const bool viscous : {true, false}) {
    RunConfig c = sph_two_vortex(32);
    c.sph.viscosity_alpha = viscous ? 1.0 : 0.0;
    c.sph.viscosity_beta = viscous ? 2.0 : 0.0;
    c.output_times = {0.1};  // 40 steps
    c.diagnostics_every = 1;
    c.pv = false;
    const RunRecord r = run_case(c);
    ASSERT_TRUE(r.complete) << r.failure;
    int rises = 0;
    for (std::size_t i = 1; i < r.diagnostics.size(); ++i)
      rises += r.diagnostics[i].energy > r.diagnostics[i - 1].energy;
    std::printf("[ measured ] %s: %d of %zu steps raise the energy; H(T) - H(0) = %.3e\n",
                viscous ? "viscous" : "inviscid", rises, r.diagnostics.size() - 1,
                r.diagnostics.back().energy - r.diagnostics.front().energy);
    if (viscous)
      EXPECT_EQ(rises, 0);
    else
      EXPECT_GT(rises, 0);
  }
}

TEST(Viscosity, RefusedForHpm) {
  EXPECT_THROW(
      load_config(std::filesystem::path(KELVIN_SOURCE_DIR) / "studies" / "two_vortex.toml", {"sph.viscosity_alpha=1"}),
      std::exception);
  EXPECT_NO_THROW(load_config(std::filesystem::path(KELVIN_SOURCE_DIR) / "studies" / "two_vortex.toml",
                              {"method.name=sph", "time.dt=0.0025", "sph.viscosity_alpha=1", "sph.viscosity_beta=2"}));
}

}  // namespace
