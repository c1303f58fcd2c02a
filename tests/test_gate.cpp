// The CI gate (issue 3 item 7; CTest label "gate"): the shipped circulation study at smoke size
// (T = 3 revolutions, M = 100 ... 1600) must give an asymptotic fit whose 95% confidence
// interval lies inside [1.8, 2.2], two-sided; and the shipped controls study, through the same
// gate, must fail every negative control (wrapped tracers where the loop crosses the boundary)
// and pass the correct scheme in both placements. Runs the real study files, records in a
// temporary folder, in well under a minute.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "solver/provenance.hpp"
#include "studies/study_runner.hpp"
#include "studies/study_spec.hpp"
#include "study_support.hpp"

using namespace kelvin::study;
namespace fs = std::filesystem;

namespace {
StudyResult run_smoke(const std::string& name) { return kelvin::testing::run_smoke_study(name); }
}  // namespace

TEST(Gate, CirculationIsSecondOrder) {
  const StudyResult r = run_smoke("circulation");
  ASSERT_EQ(r.gate.size(), 1u);
  const GateVerdict& g = r.gate.front();
  EXPECT_EQ(g.fit.status, FitStatus::asymptotic) << g.detail;
  EXPECT_GE(g.fit.ci_low, 1.8) << g.detail;
  EXPECT_LE(g.fit.ci_high, 2.2) << g.detail;
  EXPECT_TRUE(g.passed) << g.detail;
  RecordProperty("gate", g.detail);
  std::printf("[gate] circulation: %s\n", g.detail.c_str());
}

TEST(Gate, EveryNegativeControlFails) {
  const StudyResult r = run_smoke("controls");
  ASSERT_GE(r.gate.size(), 5u);
  std::set<std::string> failed_controls;
  for (const auto& g : r.gate) {
    std::printf("[gate] %-40s %s  %s\n", g.variant.c_str(), g.passed ? "pass" : "FAIL", g.detail.c_str());
    EXPECT_TRUE(g.as_expected) << g.variant << ": expected " << g.expect << ", " << g.detail;
    if (g.variant.rfind("correct", 0) == 0) EXPECT_TRUE(g.passed) << g.variant;
    else if (!g.passed) failed_controls.insert(g.variant.substr(0, g.variant.find("-translated")));
  }
  for (const char* c : {"grid_gradient_force", "explicit_coriolis", "circulation_without_rotation", "wrap_tracers"})
    EXPECT_TRUE(failed_controls.count(c)) << c << " was not caught by the gate in any placement";
}
