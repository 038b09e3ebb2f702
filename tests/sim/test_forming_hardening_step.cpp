// Time-step convergence of the pyramid's thinnest wall with strain hardening
// (Params::plastic_hardening_ratio = 1, the value test_forming_convergence's mesh study uses): the
// thinnest 5 mm patch (pyramid_wall.hpp) at three step sizes, every step limit (relaxation, raise
// travel, vacuum step and move bound) scaled together as test_forming_convergence's step tests
// do. docs/simulation.md, Tests, gives the study behind the tolerance.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "pyramid_wall.hpp"

namespace tf::sim {
namespace {

TEST(FormingHardeningStep, PyramidThinnestPatchWithHardeningAgreesAcrossThreeTimeSteps) {
  // 2400 triangles (about 7 s, 6.8 s CPU, on the 2-core machine at load 2-3), 2x / 1x /
  // 0.5x the tests' step limits. Measured (Dec 21, after main's squeeze-sized vacuum steps, the
  // study below, kappa = 1): patch 0.7159 / 0.7099 / 0.7106, differences 0.0060, 0.0007. Over six
  // lattices (1200, 2200, 2300, 2400, 2600, 4800 triangles) the patch moves by at most 0.0094
  // between any two of 2x, 1x, 0.5x and by at most 0.0091 from 1x to 0.25x, while it moves by
  // 0.013 between neighbouring lattices (2200 ... 2600 triangles) at the same step: the step's
  // effect is at the level of the lattice's scatter (the contact sequence), so no order is
  // observable and the tests' step limits are converged for it. 4x is left out: there the
  // contact sequence gives outliers (1200 triangles: 0.6765 against 0.7129 at 1x).
  // Tolerance: 0.02, about twice the largest spread measured over the six lattices. What it
  // separates: the paper's law (kappa = 0) on the same runs gives 0.3560 / 0.2811 / 0.2811 (a
  // spread of 0.075). Not caught here: the creep law of before (relaxation after the solve,
  // injected for the check) with kappa = 1 spreads by only 0.005 at these steps (0.6965 / 0.6914
  // / 0.6927, 0.018 below the law's own); test_plasticity catches that one.
  const int triangles = 2400;
  const double kappa = 1.0;
  const double scales[3] = {2.0, 1.0, 0.5};
  std::vector<double> patch;
  for (double s : scales) {
    const test::WallThickness w = test::pyramid_wall(test::scaled_steps(triangles, s), kappa);
    std::printf("%d triangles, hardening %.1f, %.1fx steps: thinnest 5 mm patch h/h0 %.4f, thinnest face %.4f, "
                "bands %.4f %.4f %.4f\n", triangles, kappa, s, w.thinnest_patch, w.thinnest_face, w.bands[0],
                w.bands[1], w.bands[2]);
    patch.push_back(w.thinnest_patch);
  }
  const double d1 = std::abs(patch[0] - patch[1]), d2 = std::abs(patch[1] - patch[2]);
  const double spread = *std::max_element(patch.begin(), patch.end()) - *std::min_element(patch.begin(), patch.end());
  std::printf("differences %.4f, %.4f (observed order %.2f; the lattice's scatter is about 0.01), spread %.4f\n", d1,
              d2, std::log(d1 / d2) / std::log(2.0), spread);
  EXPECT_LT(spread, 0.02);
  // Hardened, the patch stays far above the paper's law's (0.28-0.36 on these runs).
  EXPECT_GT(*std::min_element(patch.begin(), patch.end()), 0.6);
}

// The study behind the figures above (about 1 min): TRI (triangles, default 1200), KAPPA (default
// 1), SCALES (default "4 2 1 0.5 0.25"), YIELD_ON_ELASTIC (Params::yield_on_elastic_strain,
// default 0); run with --gtest_also_run_disabled_tests.
TEST(FormingHardeningStep, DISABLED_StepStudy) {
  const int n = std::atoi(std::getenv("TRI") ? std::getenv("TRI") : "1200");
  const double kappa = std::atof(std::getenv("KAPPA") ? std::getenv("KAPPA") : "1");
  Params p = test::small_machine();
  p.plastic_hardening_ratio = kappa;
  p.yield_on_elastic_strain = std::atof(std::getenv("YIELD_ON_ELASTIC") ? std::getenv("YIELD_ON_ELASTIC") : "0");
  std::vector<double> scales;
  for (const char* q = std::getenv("SCALES") ? std::getenv("SCALES") : "4 2 1 0.5 0.25"; *q;) {
    char* e;
    scales.push_back(std::strtod(q, &e));
    if (e == q) break;
    q = e;
  }
  for (double s : scales) {
    const auto t0 = std::chrono::steady_clock::now();
    const test::WallThickness w = test::pyramid_wall(test::scaled_steps(n, s), p);
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("%d triangles, hardening %.2f, yield on elastic %g, %.2fx steps: patch %.4f, face %.4f, thinnest band %.4f (%.1f s); "
                "accepted steps per phase", n, kappa, p.yield_on_elastic_strain, s, w.thinnest_patch, w.thinnest_face, w.thinnest_band, sec);
    for (int k : w.steps) std::printf(" %d", k);
    std::printf("\n");
    std::fflush(stdout);
  }
}

}  // namespace
}  // namespace tf::sim
