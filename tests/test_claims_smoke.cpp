// The studies of the paper's claims at smoke size (64^2 particles), run in-process from the shipped
// study files (tests/study_support.hpp), in a few seconds each:
//   sph-circulation:         every gate verdict as the recipe expects; Wendland C2 second order in M
//                            with a zero limit at both hs; the truncated Gaussian's Richardson limit
//                            far above the C2-cut Gaussian's (the stall is the truncation);
//   integrators-circulation: the three splittings pass order, defect and dt-consistency; the
//                            midpoint-Coriolis control fails with a defect that scales as dt^2;
//   alpha:                   HPM passes the gate at every alpha = 0 ... 4 dx;
//   nonrotating:             f0 = 0 Taylor-Green and the two vortices (out of balance): second order in M
//                            with a zero limit for HPM and for SPH inside its window.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include "studies/study_runner.hpp"
#include "study_support.hpp"

using namespace kelvin::study;

namespace {

std::map<std::string, const GateVerdict*> by_variant(const StudyResult& r) {
  std::map<std::string, const GateVerdict*> m;
  for (const auto& g : r.gate) m[g.variant] = &g;
  return m;
}

TEST(ClaimsSmoke, SphCirculationPerKernel) {
  const StudyResult r = kelvin::testing::run_smoke_study("sph-circulation");
  EXPECT_TRUE(r.gate_ok());
  const auto g = by_variant(r);
  for (const char* v : {"wendland_c2-h1.3", "wendland_c2-h2.0"}) {
    ASSERT_TRUE(g.count(v)) << v;
    EXPECT_TRUE(g.at(v)->passed) << v << ": " << g.at(v)->detail;
  }
  const double trunc = std::abs(g.at("gaussian-h1.3")->limit.e_inf);
  const double smooth = std::abs(g.at("gaussian_c2-h1.3")->limit.e_inf);
  std::printf("[ measured ] |e_inf| truncated Gaussian %.2e, C2-cut Gaussian %.2e\n", trunc, smooth);
  // Measured 9.3e-9 against 1.6e-12: the cut's force jump, not the Gaussian shape, makes the stall.
  EXPECT_GT(trunc, 100 * smooth);
}

TEST(ClaimsSmoke, IntegratorsCirculation) {
  const StudyResult r = kelvin::testing::run_smoke_study("integrators-circulation");
  EXPECT_TRUE(r.gate_ok());
  const auto g = by_variant(r);
  for (const char* v : {"strang", "yoshida", "verlet"}) {
    ASSERT_TRUE(g.count(v)) << v;
    EXPECT_TRUE(g.at(v)->passed) << v << ": " << g.at(v)->detail;
  }
  ASSERT_TRUE(g.count("verlet_midpoint_coriolis"));
  EXPECT_FALSE(g.at("verlet_midpoint_coriolis")->passed);
  // The control's defect against dt: e_inf per dt from the fits, ratio 4 per halving (O(dt^2)).
  std::map<double, double> e;
  for (const auto& a : r.table.analyze())
    if (a.series.variant.rfind("verlet_midpoint_coriolis dt=", 0) == 0)
      e[std::stod(a.series.variant.substr(std::string("verlet_midpoint_coriolis dt=").size()))] = a.limit.e_inf;
  ASSERT_EQ(e.size(), 3u);
  for (auto it = std::next(e.begin()); it != e.end(); ++it) {
    const double ratio = it->second / std::prev(it)->second;
    std::printf("[ measured ] midpoint-Coriolis e_inf(%.3g) / e_inf(%.3g) = %.3f\n", it->first, std::prev(it)->first,
                ratio);
    EXPECT_NEAR(ratio, 4.0, 0.2);  // (dt ratio 2)^2, with the O(dt^4) remainder and the uncertainty u
  }
}

TEST(ClaimsSmoke, AlphaKeepsCirculation) {
  const StudyResult r = kelvin::testing::run_smoke_study("alpha");
  EXPECT_TRUE(r.gate_ok());
  ASSERT_EQ(r.gate.size(), 5u);
  for (const auto& v : r.gate) EXPECT_TRUE(v.passed) << v.variant << ": " << v.detail;
}

TEST(ClaimsSmoke, NonRotatingTheorem) {
  const StudyResult r = kelvin::testing::run_smoke_study("nonrotating");
  int checked = 0;
  for (const auto& a : r.table.analyze()) {
    // SPH at hs = 1.3 dp and t = 0.16 is outside its particle-scale window (sph-circulation).
    if (a.series.variant == "sph-wendland_c2-h1.3-t0.16") continue;
    ++checked;
    EXPECT_TRUE(within(a.fit, 1.8, 2.2)) << a.series.variant << ": order " << a.fit.order << " " << a.fit.note;
    EXPECT_EQ(a.limit.status, LimitStatus::consistent) << a.series.variant << ": " << a.limit.note;
  }
  EXPECT_EQ(checked, 8);  // 4 Taylor-Green, 4 vortex series
}

}  // namespace
