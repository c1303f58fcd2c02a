// Label-space adapted loops (docs/method.md section 5.2, solver/loops/adapted.hpp):
//   the map Theta is monotone and periodic and its Newton inverse holds to round-off;
//   an adapted ring reproduces C(0) (solid rotation: f0 pi r^2 exactly; the two-vortex field:
//   the uniform ring's converged spectral sum);
//   adapted and uniform rings of the same circle give the same circulation later, within their
//   own quadrature errors;
//   the points stay material: an adapted ring's tracer has bitwise the trajectory of a tracer
//   started at the same position in another ring;
//   bad input (a non-monotone density, floor <= 0, missing pilot data, a wrong ring) is refused
//   with a message naming the field, exit status 2, and nothing written.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <sstream>

#include "cli_support.hpp"
#include "io/config_io.hpp"
#include "solver/loops/adapted.hpp"
#include "solver/loops/loops.hpp"
#include "solver/run/run.hpp"
#include "test_support.hpp"

using namespace kelvin;
namespace fs = std::filesystem;

namespace {
constexpr double kPi = std::numbers::pi;
// A strongly non-uniform density (rho from about 0.55 to 1.7): rho = 1 + 0.5 cos s + 0.2 sin s
// + 0.1 cos 2s - 0.1 sin 3s.
const std::vector<double> kDensity = {1, 0.5, 0.2, 0.1, 0, 0, -0.1};

RingSpec circle_ring(std::size_t M, bool adapted) {
  RingSpec r;
  r.M = M;
  r.sample_M = {M / 2, M};
  r.adapted = adapted;
  if (adapted) r.density = kDensity;
  return r;
}
}  // namespace

TEST(AdaptedMap, MonotonePeriodicAndInvertedToRoundOff) {
  const LabelMap map(kDensity);
  EXPECT_GT(density_lower_bound(kDensity), 0.05);
  EXPECT_EQ(map.theta(0), 0.0);
  EXPECT_NEAR(map.theta(2 * kPi), 2 * kPi, 8 * std::numeric_limits<double>::epsilon() * 2 * kPi);
  const double ulp = std::numeric_limits<double>::epsilon() * 2 * kPi;
  double prev = -1, worst = 0;
  for (int j = 0; j <= 20000; ++j) {
    const double th = 2 * kPi * j / 20000.0;
    const double s = map.s_of_theta(th);
    EXPECT_GT(s, prev) << "phi not increasing at theta = " << th;
    prev = s;
    worst = std::max(worst, std::abs(map.theta(s) - th));
    // Periodic: Theta(s + 2 pi) = Theta(s) + 2 pi.
    EXPECT_NEAR(map.theta(s + 2 * kPi) - map.theta(s), 2 * kPi, 16 * ulp);
  }
  EXPECT_LE(worst, 4 * ulp) << "Newton inverse not at round-off";
  // dTheta/ds is rho / a0 (a central difference of Theta, error O(h^2)).
  const double h = 1e-5;
  for (double s : {0.3, 1.7, 4.4})
    EXPECT_NEAR((map.theta(s + h) - map.theta(s - h)) / (2 * h), map.dtheta_ds(s), 1e-9);
}

TEST(AdaptedMap, NonMonotoneOrMalformedDensityIsRefused) {
  EXPECT_NE(density_problem({1, 1.5, 0}), "");       // rho(pi) = -0.5
  EXPECT_NE(density_problem({1, 0.5}), "");          // even length
  EXPECT_NE(density_problem({-1}), "");              // a0 <= 0
  EXPECT_NE(density_problem({1, NAN, 0}), "");       // not finite
  std::vector<double> many(2 * kMaxDensityModes + 3, 0.0);
  many[0] = 1;
  EXPECT_NE(density_problem(many), "");  // too many modes (a uniform density otherwise)
  many.resize(2 * kMaxDensityModes + 1);
  EXPECT_EQ(density_problem(many), "");
  EXPECT_EQ(density_problem(kDensity), "");
  EXPECT_THROW(LabelMap({1, 1.5, 0}), std::invalid_argument);
}

// Solid rotation of the loop (initial.kind = rest: u = 0, a = (f0/2) J X): C = f0 pi r^2 for any
// placement of the points; the spectral sum in theta integrates (f0/2) r^2 dphi/dtheta, whose
// trapezoidal error is the aliasing of an entire function: round-off at M = 256.
TEST(AdaptedLoop, ReproducesInitialCirculation) {
  RunConfig c = kelvin::testing::small_two_vortex(32, 16);
  c.initial.kind = InitialKind::rest;
  c.rings = {circle_ring(256, true)};
  c.rings[0].radius = 1.3;
  kelvin::testing::Sim sim(c);
  const double exact = c.physics.f0 * kPi * 1.3 * 1.3;
  const auto cs = circulation_sum(sim.tr, sim.tr.rings[0], 256, c.physics, Quadrature::spectral);
  EXPECT_LE(std::abs(cs.value - exact), 8 * 0x1p-53 * cs.abs_sum * 256) << cs.value << " vs " << exact;
  // The points are not uniform in s, yet they are on the circle.
  double dmin = INFINITY, dmax = 0;
  for (std::size_t m = 0; m < 256; ++m) {
    const std::size_t n = (m + 1) % 256;
    const double d = std::hypot(sim.tr.p.x[n] - sim.tr.p.x[m], sim.tr.p.y[n] - sim.tr.p.y[m]);
    dmin = std::min(dmin, d), dmax = std::max(dmax, d);
    EXPECT_NEAR(std::hypot(sim.tr.p.x[m], sim.tr.p.y[m]), 1.3, 1e-15);
  }
  // Spacing ~ 2 pi r a0 / (M rho): its range is the density's.
  double rmin = INFINITY, rmax = 0;
  const LabelMap map(kDensity);
  for (int j = 0; j < 4096; ++j) {
    const double r = map.density(2 * kPi * j / 4096.0);
    rmin = std::min(rmin, r), rmax = std::max(rmax, r);
  }
  EXPECT_GT(rmax / rmin, 2.5);
  EXPECT_NEAR((dmax / dmin) / (rmax / rmin), 1.0, 0.05);

  // The two-vortex field with the analytic initial velocity (tracer_velocity = smooth: an
  // entire integrand, so the spectral sum converges exponentially in either parameter): the
  // adapted ring of 512 against the uniform ring of 4096, both at round-off.
  RunConfig v = kelvin::testing::small_two_vortex(64, 16);
  v.initial.tracer_velocity = TracerVelocity::smooth;
  v.rings = {circle_ring(512, true), circle_ring(4096, false)};
  kelvin::testing::Sim sv(v);
  const double ca = circulation_sum(sv.tr, sv.tr.rings[0], 512, v.physics, Quadrature::spectral).value;
  const double cu = circulation_sum(sv.tr, sv.tr.rings[1], 4096, v.physics, Quadrature::spectral).value;
  EXPECT_LE(std::abs(ca - cu), 1e-12 * std::abs(cu)) << ca << " vs " << cu;
}

// Two rings on the same circle, uniform and adapted, carried 1 revolution: the same material
// loop, so the same circulation; each sum's error is estimated by its change from M/2 to M
// (an upper bound for a series converging at least geometrically), plus the round-off bound.
TEST(AdaptedLoop, SameCirculationAsUniformLaterWithinErrors) {
  RunConfig c = kelvin::testing::small_two_vortex(64, 16);
  c.rings = {circle_ring(512, false), circle_ring(512, true)};
  c.output_times = {2.0};  // 1 revolution
  const RunRecord rec = run_case(c);
  for (Quadrature q : {Quadrature::central, Quadrature::spectral}) {
    double C[2][2] = {}, S[2] = {};
    for (const auto& row : rec.circulation)
      if (row.t > 0)
        for (int j = 0; j < 2; ++j)
          if (row.M == (j ? 512u : 256u)) {
            C[row.ring][j] = row.value(q).circulation;
            if (j) S[row.ring] = row.value(q).abs_sum;
          }
    const double err_u = std::abs(C[0][1] - C[0][0]), err_a = std::abs(C[1][1] - C[1][0]);
    const double round = 2 * 1028 * 0x1p-53 * (S[0] + S[1]);
    SCOPED_TRACE(quadrature_name(q));
    EXPECT_GT(C[0][1], 0);
    EXPECT_LE(std::abs(C[0][1] - C[1][1]), err_u + err_a + round)
        << "uniform " << C[0][1] << " adapted " << C[1][1] << " errors " << err_u << " " << err_a;
  }
}

// The points stay material: ring 1 is a polyline whose first vertex is exactly tracer k of the
// adapted ring 0 (a polyline's tracer 0 sits on its first vertex), so the two start at the same
// bits and must stay at the same bits: tracers are passive and each is moved by the same map.
// A uniform polyline's tracer m sits at arc length (total m) / M from the first vertex, evaluated
// in that order as before adapted rings existed, so uniform polyline rings (the av-loops case)
// keep their bits. Written out here point by point as the plain placement.
TEST(UniformLoop, PolylineTracersKeepTheirArcLengthPlacementBitwise) {
  RingSpec r;
  r.shape = RingShape::polyline;
  r.points = {{0.1, 0.2}, {0.8, 0.2}, {0.8, 0.9}, {0.1, 0.9}};  // a square of side about 0.7
  r.M = 1000;
  r.sample_M = {1000};
  const Tracers t = make_tracers({r});
  double cum[5] = {0.0};
  for (std::size_t i = 0; i < 4; ++i) {
    const auto& a = r.points[i];
    const auto& b = r.points[(i + 1) % 4];
    cum[i + 1] = cum[i] + std::hypot(b[0] - a[0], b[1] - a[1]);
  }
  std::size_t mismatches = 0;
  for (std::size_t m = 0; m < r.M; ++m) {
    const double target = cum[4] * static_cast<double>(m) / static_cast<double>(r.M);
    std::size_t seg = 0;
    while (seg + 1 < 4 && cum[seg + 1] <= target) ++seg;
    const auto& a = r.points[seg];
    const auto& b = r.points[(seg + 1) % 4];
    const double f = (target - cum[seg]) / (cum[seg + 1] - cum[seg]);
    mismatches += t.p.x[m] != a[0] + f * (b[0] - a[0]) || t.p.y[m] != a[1] + f * (b[1] - a[1]);
  }
  EXPECT_EQ(mismatches, 0u);
}

TEST(AdaptedLoop, TracersAreBitwiseMaterial) {
  RunConfig c = kelvin::testing::small_two_vortex(64, 16);
  c.rings = {circle_ring(256, true)};
  const Tracers t0 = make_tracers(c.rings);
  for (std::size_t k : {std::size_t{37}, std::size_t{200}}) {
    RunConfig c2 = c;
    RingSpec poly;
    poly.shape = RingShape::polyline;
    const double x = t0.p.x[k], y = t0.p.y[k];
    poly.points = {{x, y}, {x + 0.05, y}, {x, y + 0.05}};
    poly.M = 8;
    poly.sample_M = {8};
    c2.rings.push_back(poly);
    kelvin::testing::Sim sim(c2);
    ASSERT_EQ(std::memcmp(&sim.tr.p.x[k], &sim.tr.p.x[256], sizeof(double)), 0);
    const IntegratorInfo& it = find_integrator("strang");
    for (int step = 0; step < 100; ++step) {
      it.step(*sim.sys, 0.01);
      ASSERT_EQ(std::memcmp(&sim.tr.p.x[k], &sim.tr.p.x[256], sizeof(double)), 0) << "x, step " << step;
      ASSERT_EQ(std::memcmp(&sim.tr.p.y[k], &sim.tr.p.y[256], sizeof(double)), 0) << "y, step " << step;
      ASSERT_EQ(std::memcmp(&sim.tr.p.u[k], &sim.tr.p.u[256], sizeof(double)), 0) << "u, step " << step;
    }
    EXPECT_GT(std::hypot(sim.tr.p.x[k] - x, sim.tr.p.y[k] - y), 0.01);  // it moved
  }
}

// The case keys: rings[i].density is required, checked and named.
TEST(AdaptedConfig, BadDensityNamesTheField) {
  const std::string base = std::string(KELVIN_SOURCE_DIR) + "/studies/two_vortex.toml";
  auto msg = [&](std::vector<std::string> sets) {
    try {
      load_config(base, sets);
    } catch (const ConfigError& e) { return std::string(e.what()); }
    return std::string();
  };
  EXPECT_NE(msg({"rings[0].parametrisation=\"adapted\""}).find("rings[0].density is required"), std::string::npos);
  EXPECT_NE(msg({"rings[0].parametrisation=\"adapted\"", "rings[0].density=[1, 1.5, 0]"}).find("rings[0].density"),
            std::string::npos);
  EXPECT_NE(msg({"rings[0].parametrisation=\"adapted\"", "rings[0].density=[1, 1.5, 0]"}).find("monotone"),
            std::string::npos);
  EXPECT_NE(msg({"rings[0].density=[1, 0.1, 0]"}).find("only for parametrisation"), std::string::npos);
  EXPECT_EQ(msg({"rings[0].parametrisation=\"adapted\"", "rings[0].density=[1, 0.1, 0]"}), "");
  // A uniform ring keeps its resolved JSON (and config hash) unchanged: no new fields.
  const RunConfig u = load_config(base);
  EXPECT_FALSE(config_to_json(u)["rings"][0].contains("parametrisation"));
  EXPECT_FALSE(config_to_json(u)["rings"][0].contains("density"));
}

// `kelvin adapt` end to end on a small pilot, and its refusals.
class AdaptCli : public kelvin::testing::KelvinCliTest {
 protected:
  std::string pilot_sets(const std::string& snapshots) {
    return " --set particles.n=32 --set hpm.grid=16 --set output.revolutions=[0.5,1]" +
           (snapshots.empty() ? std::string() : " --set output.snapshots=" + snapshots) +
           " --set output.snapshot_grid=16 --set rings[0].M=256 --set rings[0].sample_M=[64,128,256] "
           "--set output.pv=false -q";
  }
  std::string base() { return kelvin::testing::shell_quote(std::string(KELVIN_SOURCE_DIR) + "/studies/two_vortex.toml"); }
};

TEST_F(AdaptCli, PilotToAdaptedRun) {
  const fs::path pilot = dir_ / "pilot", sets = dir_ / "adapted.txt";
  ASSERT_EQ(kelvin("run " + base() + " --out " + kelvin::testing::shell_quote(pilot.string()) + pilot_sets("[0.5,1]")).exit_code, 0);
  const auto r = kelvin("adapt " + kelvin::testing::shell_quote(pilot.string()) + " --modes 16 --out " +
                        kelvin::testing::shell_quote(sets.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string text = kelvin::testing::read_file(sets);
  EXPECT_NE(text.find("rings[0].parametrisation=\"adapted\"\n"), std::string::npos);
  EXPECT_NE(text.find("# pilot t = 2: M 256"), std::string::npos) << text;
  // The two override lines feed a run, whose summary carries the density (33 coefficients).
  std::string args;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line[0] != '#') args += " --set " + kelvin::testing::shell_quote(line);
  const fs::path run = dir_ / "adapted";
  const auto a = kelvin("run " + base() + " --out " + kelvin::testing::shell_quote(run.string()) + pilot_sets("") + args);
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const auto sj = nlohmann::json::parse(kelvin::testing::read_file(run / "summary.json"));
  EXPECT_EQ(sj["config"]["rings"][0]["parametrisation"], "adapted");
  EXPECT_EQ(sj["config"]["rings"][0]["density"].size(), 33u);
}

TEST_F(AdaptCli, BadInputIsRefusedAndWritesNothing) {
  const fs::path pilot = dir_ / "pilot", out = dir_ / "out.txt";
  const std::string o = " --out " + kelvin::testing::shell_quote(out.string());
  // Missing pilot data: no such folder; then a pilot without snapshots; then one missing a time.
  auto r = kelvin("adapt " + kelvin::testing::shell_quote((dir_ / "nothing").string()) + o);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("missing pilot data"), std::string::npos) << r.err;
  ASSERT_EQ(kelvin("run " + base() + " --out " + kelvin::testing::shell_quote(pilot.string()) + pilot_sets("[1]")).exit_code, 0);
  r = kelvin("adapt " + kelvin::testing::shell_quote(pilot.string()) + o);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("output time t = 1 has no snapshot"), std::string::npos) << r.err;
  ASSERT_EQ(kelvin("run " + base() + " --out " + kelvin::testing::shell_quote(pilot.string()) + pilot_sets("[0.5,1]")).exit_code, 0);
  r = kelvin("adapt " + kelvin::testing::shell_quote(pilot.string()) + " --ring 3" + o);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--ring 3 does not exist"), std::string::npos) << r.err;
  r = kelvin("adapt " + kelvin::testing::shell_quote(pilot.string()) + " --floor 0" + o);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--floor"), std::string::npos) << r.err;
  r = kelvin("adapt " + kelvin::testing::shell_quote(pilot.string()) + " --modes 200" + o);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("modes = 200"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  // And a run with a non-monotone density writes nothing.
  const fs::path bad = dir_ / "bad";
  r = kelvin("run " + base() + " --out " + kelvin::testing::shell_quote(bad.string()) + pilot_sets("") +
             " --set 'rings[0].parametrisation=\"adapted\"' --set 'rings[0].density=[1,0,1.2]'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("rings[0].density"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(bad));
}

// The merger study at smoke size (T = 3, M = 100 ... 3200, uniform and adapted loops): the
// points-needed table has a row per quantity and variant, and what it says follows from the
// series (points_needed against the series' own errors); the adapted loops' central sum is at
// second order like the uniform one's, and at M = 3200 uniform and adapted spectral sums agree
// within the central sums' errors (the same material loop).
#include "studies/points_needed.hpp"
#include "study_support.hpp"

TEST(AdaptedStudy, MergerSmokePointsNeeded) {
  const study::StudyResult r = kelvin::testing::run_smoke_study("merger");
  const study::StudySpec spec = study::load_study(fs::path(KELVIN_SOURCE_DIR) / "studies" / "merger.toml", "smoke");
  ASSERT_TRUE(spec.points_needed.enabled);
  const auto rows = study::build_points_needed(spec.points_needed, r.table);
  EXPECT_EQ(rows.size(), 4u * spec.variants.size());  // T = 3 only, 4 quadratures
  std::map<std::string, double> finest;
  for (const auto& row : rows) {
    const study::Series* s = r.table.find(row.quantity, "M", row.t_revolutions, row.variant);
    ASSERT_NE(s, nullptr);
    for (std::size_t i = 0; i < spec.points_needed.targets.size(); ++i) {
      const double m = row.needed[i], target = spec.points_needed.targets[i];
      for (const auto& p : s->points)
        if (std::isfinite(m) && p.value >= m) {
          EXPECT_LE(std::abs(p.error), target) << row.quantity << " " << row.variant;
        }
    }
    finest[row.quantity + "/" + row.variant] = row.finest_error;
    std::printf("[measured] merger smoke T = 3 %-22s %-16s finest |e| %.3g, M for 1e-8: %g\n", row.quantity.c_str(),
                row.variant.c_str(), std::abs(row.finest_error), row.needed.back());
  }
  for (const auto& a : r.table.analyze())
    if (a.series.quantity == "circulation") {
      EXPECT_TRUE(a.within_expected) << a.series.variant << ": " << a.judgement;
    }
  const double tol = std::abs(finest["circulation/uniform"]) + std::abs(finest["circulation/adapted"]);
  EXPECT_LE(std::abs(finest["circulation_spectral/uniform"] - finest["circulation_spectral/adapted"]), tol);
  const auto files = study::format_points_needed(spec.points_needed, rows, r.table);
  EXPECT_NE(files[0].second.find("**commit**"), std::string::npos);
  EXPECT_NE(files[0].second.find("**simd_target**"), std::string::npos);
  EXPECT_NE(files[1].second.find("M_for_1e-08"), std::string::npos);
}
