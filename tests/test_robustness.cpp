// Numerical faults and interruptions (issue 7): a run that blows up stops with a message naming
// the step and time, keeps the diagnostics recorded so far and marks them incomplete; a time
// step above the linear stability bound is refused (unless forced) before anything is written;
// SIGINT / SIGTERM end a run with its partial outputs marked incomplete, and end a study with
// every finished case intact, so a rerun resumes.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "cli_support.hpp"
#include "solver/interrupt.hpp"
#include "solver/run.hpp"
#include "solver/stability.hpp"

using kelvin::testing::read_file;
using kelvin::testing::shell_quote;
namespace fs = std::filesystem;

namespace {
class Robustness : public kelvin::testing::KelvinCliTest {
 protected:
  std::string ref() { return shell_quote((fs::path(KELVIN_SOURCE_DIR) / "studies" / "two_vortex.toml").string()); }
};
}  // namespace

TEST_F(Robustness, BlowUpStopsWithStepAndKeepsDiagnostics) {
  // RK4 far outside its stability region (forced): the state overflows within a few hundred steps.
  const fs::path out = dir_ / "blowup";
  const auto r = kelvin("run " + ref() + " --out " + shell_quote(out.string()) +
                        " -q --set time.integrator=rk4 --set time.dt=0.5 --set time.allow_unstable=true"
                        " --set output.revolutions=[200] --set particles.n=32 --set hpm.grid=8");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("numerical fault at step"), std::string::npos) << r.err;
  const auto j = nlohmann::json::parse(read_file(out / "summary.json"));
  EXPECT_FALSE(j["complete"].get<bool>());
  EXPECT_NE(j["failure"].get<std::string>().find("non-finite"), std::string::npos);
  const long steps = j["steps"].get<long>();
  EXPECT_GT(steps, 0);
  EXPECT_LT(steps, 800);
  // The diagnostics run up to the last good step (one row a step here), with a finite energy.
  const std::string diag = read_file(out / "diagnostics.csv");
  const std::size_t last = diag.rfind('\n', diag.size() - 2);
  std::istringstream row(diag.substr(last + 1));
  std::vector<double> f;
  for (std::string cell; std::getline(row, cell, ',');) f.push_back(std::stod(cell));
  ASSERT_GE(f.size(), 7u);
  EXPECT_DOUBLE_EQ(f[0], steps * 0.5);  // t of the last good step
  EXPECT_TRUE(std::isfinite(f[5])) << "energy " << f[5];
}

TEST_F(Robustness, TimeStepAboveTheStabilityBoundIsRefused) {
  kelvin::RunConfig c;
  const auto b = kelvin::stability_bound(c);
  EXPECT_NEAR(b.dt_max, 2 / std::sqrt(c.physics.f0 * c.physics.f0 + c.physics.c0 * c.physics.H /
                                                      std::pow(2 * c.physics.L / 32, 2)), 1e-12);
  const fs::path out = dir_ / "unstable";
  auto r = kelvin("run " + ref() + " --out " + shell_quote(out.string()) + " --set time.dt=0.125");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("time.dt = 0.125 is above the linear stability bound"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("time.allow_unstable"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  // Above half the bound: a warning, and the run goes ahead.
  r = kelvin("run " + ref() + " --out " + shell_quote(out.string()) +
             " --set time.dt=0.08 --set output.times=[0.16] --set particles.n=64");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: time.dt = 0.08 is above half the linear stability bound"), std::string::npos) << r.err;
}

TEST_F(Robustness, InterruptRequestEndsTheRunCleanly) {
  kelvin::RunConfig c;
  c.n_side = 16;
  c.hpm.grid = 8;
  c.output_times = {0.1};
  kelvin::request_interrupt(2);
  const kelvin::RunRecord rec = kelvin::run_case(c);
  kelvin::clear_interrupt();
  EXPECT_FALSE(rec.complete);
  EXPECT_EQ(rec.signal, 2);
  EXPECT_EQ(rec.steps, 0);
  EXPECT_NE(rec.failure.find("before step 1"), std::string::npos) << rec.failure;
  ASSERT_EQ(rec.diagnostics.size(), 1u);  // t = 0 only
}

TEST_F(Robustness, SigintDuringARunLeavesIncompleteOutputs) {
  const fs::path out = dir_ / "sigint";
  // The reference case takes about 3 s; SIGINT after 0.7 s.
  const auto r = kelvin_raw("timeout --preserve-status -s INT 0.7 " + shell_quote(KELVIN_EXE) + " run " + ref() +
                            " --out " + shell_quote(out.string()) + " -q");
  EXPECT_EQ(r.exit_code, 130) << r.err;
  const auto j = nlohmann::json::parse(read_file(out / "summary.json"));
  EXPECT_FALSE(j["complete"].get<bool>());
  EXPECT_EQ(j["signal"].get<int>(), 2);
  for (const auto& e : fs::directory_iterator(out))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << "left behind: " << e.path();
}

TEST_F(Robustness, SigtermDuringAStudyKeepsFinishedCasesAndResumes) {
  const std::string spec = shell_quote((fs::path(KELVIN_SOURCE_DIR) / "studies" / "controls.toml").string());
  const fs::path out = dir_ / "study";
  // SIGTERM as soon as the first case record exists (polled; at most 5 minutes, for slow
  // sanitizer builds), so one or a few cases are finished and the rest are not.
  const std::string script =
      shell_quote(KELVIN_EXE) + " study " + spec + " --size smoke -q --out " + shell_quote(out.string()) +
      " & pid=$!; for i in $(seq 3000); do ls " + shell_quote((out / "cases").string()) +
      "/*.json >/dev/null 2>&1 && break; sleep 0.1; done; kill -TERM $pid; wait $pid";
  auto r = kelvin_raw("bash -c " + shell_quote(script));
  EXPECT_EQ(r.exit_code, 143) << r.err;
  std::size_t done = 0;
  for (const auto& e : fs::directory_iterator(out / "cases")) {
    EXPECT_EQ(e.path().extension(), ".json") << "left behind: " << e.path();
    ++done;
  }
  EXPECT_GE(done, 1u);
  EXPECT_LT(done, 10u);
  r = kelvin("study " + spec + " --size smoke --out " + shell_quote(out.string()));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  std::size_t reused = 0;
  for (std::size_t p = r.err.find("reused"); p != std::string::npos; p = r.err.find("reused", p + 1)) ++reused;
  EXPECT_EQ(reused, done) << r.err;
  EXPECT_TRUE(fs::exists(out / "gate.json"));
}
