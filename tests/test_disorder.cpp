// The disorder runs (studies/disorder.toml, make study-disorder) at smoke size: 64^2 particles to
// t = 1.5, the SPH particle-noise ratio r = E_noise / K (u-bar of eq. 3.4 with the SPH kernel,
// RunRecord::sph_noise) grows by orders of magnitude past 1% of the kinetic energy, while HPM's (u-bar
// on its grid, RunRecord::noise) stays where it started; each method records only its own series.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "io/config_io.hpp"
#include "solver/run/run.hpp"

namespace {

using namespace kelvin;

RunRecord smoke(const std::vector<std::string>& extra) {
  std::vector<std::string> set = {"particles.n=64", "hpm.grid=16",
                                  "output.times=[0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1, 1.1, 1.2, 1.3, 1.4, 1.5]"};
  set.insert(set.end(), extra.begin(), extra.end());
  const RunRecord r = run_case(load_config(std::filesystem::path(KELVIN_SOURCE_DIR) / "studies" / "disorder.toml", set));
  EXPECT_TRUE(r.complete) << r.failure;
  return r;
}

double ratio(const NoiseRow& n) { return n.noise_energy / n.kinetic; }

TEST(DisorderSmoke, SphNoiseGrowsPastOnePercentHpmStaysFlat) {
  const RunRecord sph = smoke({});
  ASSERT_EQ(sph.sph_noise.size(), 16u);
  EXPECT_TRUE(sph.noise.empty());  // the HPM-calibrated indicator's series stays HPM's
  const double s0 = ratio(sph.sph_noise.front()), s1 = ratio(sph.sph_noise.back());
  const RunRecord hpm = smoke({"method.name=hpm", "time.dt=0.01"});
  ASSERT_EQ(hpm.noise.size(), 16u);
  EXPECT_TRUE(hpm.sph_noise.empty());
  const double h0 = ratio(hpm.noise.front()), h1 = ratio(hpm.noise.back());
  std::printf("[ measured ] E_noise/K: SPH %.2e -> %.2e, HPM %.2e -> %.2e (t = 0 -> 1.5)\n", s0, s1, h0, h1);
  // Measured 6.3e-5 -> 0.13 (SPH, Wendland C2, hs = 1.3 dp) and 5.28e-3 -> 5.28e-3 (HPM).
  EXPECT_GT(s1, 100 * s0);
  EXPECT_GT(s1, 0.01);
  EXPECT_LT(std::abs(h1 / h0 - 1), 0.1);
}

}  // namespace
