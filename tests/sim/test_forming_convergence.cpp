// Convergence of what the forming simulation is used for, the formed wall thickness, on coarse
// meshes (each run a few seconds): in the mesh, at three resolutions, and in the time step, at
// three scales of every step limit (relaxation, raise, vacuum step and the vacuum move bound
// together), on the conical cavity of test_forming_cone and the pyramid of test_forming_pyramid.
// What converges and what does not yet is stated at each test with the measured figures.
// The quantities are band medians of h/h0 on the walls (a single crushed or torn face cannot
// move them), the thinnest band, the thinnest face and, on the pyramid, the thinnest 5 mm patch.
// With the paper's creep law the pyramid's thinnest face has no mesh limit (it localises at the
// contact line of the raise, docs/simulation.md "The pyramid's thinnest wall"); with strain
// hardening it is bounded and the patch converges. Observed orders are printed and stated in
// docs/simulation.md.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "cone_mold.hpp"
#include "pyramid_wall.hpp"
#include "tf/sim/forming/forming.hpp"
#include "tf/sim/mold/example_molds.hpp"
#include "small_machine.hpp"

namespace tf::sim {
namespace {

using test::pyramid_wall;
using test::scaled_steps;
using test::WallThickness;

WallThickness cone_wall(const SimulationOptions& o) {
  const test::ConeCase cc;
  const Mesh mold = cc.mold();
  const Params p = cc.params();
  const FormingResult r = simulate_forming(mold, p, o);
  EXPECT_TRUE(r.completed) << r.termination;
  const test::WallProfile w = test::cone_wall_profile(cc, mold, r, p.sheet_thickness_mm * 1e-3, 4, 0.8);
  WallThickness t;
  t.bands = w.median;
  t.thinnest_band = *std::min_element(w.median.begin(), w.median.end());
  t.thinnest_face = w.min_on_wall;
  return t;
}

// Differences between successive runs (coarse - middle, middle - fine) of the thinnest band
// and the largest band difference; observed order log(d1 / d2) / log(ratio).
struct Study {
  double d1 = 0, d2 = 0, band_d1 = 0, band_d2 = 0;
  double order(double ratio) const { return std::log(d1 / d2) / std::log(ratio); }
};

Study compare(const std::string& what, const std::vector<WallThickness>& runs, const char* labels[3], double ratio) {
  Study s;
  s.d1 = std::abs(runs[0].thinnest_band - runs[1].thinnest_band);
  s.d2 = std::abs(runs[1].thinnest_band - runs[2].thinnest_band);
  for (size_t b = 0; b < runs[0].bands.size(); ++b) {
    s.band_d1 = std::max(s.band_d1, std::abs(runs[0].bands[b] - runs[1].bands[b]));
    s.band_d2 = std::max(s.band_d2, std::abs(runs[1].bands[b] - runs[2].bands[b]));
  }
  for (int k = 0; k < 3; ++k) {
    std::printf("%s %s: thinnest band h/h0 %.4f, thinnest face %.4f, bands", what.c_str(), labels[k],
                runs[k].thinnest_band, runs[k].thinnest_face);
    for (double b : runs[k].bands) std::printf(" %.4f", b);
    std::printf("\n");
  }
  std::printf("%s: thinnest band differences %.4f, %.4f (observed order %.2f); largest band differences %.4f, %.4f\n",
              what.c_str(), s.d1, s.d2, s.order(ratio), s.band_d1, s.band_d2);
  return s;
}

TEST(FormingConvergence, ConeThinnestWallAgreesAcrossThreeMeshes) {
  const char* labels[3] = {"600 triangles", "1200 triangles", "2400 triangles"};
  std::vector<WallThickness> runs;
  for (int n : {600, 1200, 2400}) runs.push_back(cone_wall(scaled_steps(n, 1.0)));
  const Study s = compare("cone, mesh", runs, labels, std::sqrt(2.0));
  // Measured (Dec 21): thinnest band 0.5012 / 0.4966 / 0.5221, differences 0.0046, 0.0255:
  // within 0.03 of each other, but no order is observable, the differences being at the level
  // of the run-to-run sensitivity to the contact sequence (starting the sheet 0.5 mm higher
  // moved the same bands by up to 0.02). Largest band differences 0.028, 0.052. With the
  // gluing-squeeze refusal (SimulationOptions::max_glue_squeeze, Dec 21): 0.5367 / 0.5268 /
  // 0.5439, differences 0.0099, 0.0171; largest band differences 0.011, 0.018.
  EXPECT_LT(std::max(s.d1, s.d2), 0.04);
  EXPECT_LT(std::max(s.band_d1, s.band_d2), 0.08);
}

TEST(FormingConvergence, ConeThinnestWallAgreesAcrossThreeStepSizes) {
  const char* labels[3] = {"4x steps", "2x steps", "1x steps"};
  std::vector<WallThickness> runs;
  for (double s : {4.0, 2.0, 1.0}) runs.push_back(cone_wall(scaled_steps(1200, s)));
  const Study s = compare("cone, step", runs, labels, 2.0);
  // Measured: thinnest band 0.5794 / 0.5071 / 0.4966, differences 0.0724, 0.0105 (observed
  // order 2.8); largest band differences 0.086, 0.029. With the gluing-squeeze refusal (Dec 21):
  // 0.5952 / 0.5393 / 0.5268, differences 0.056, 0.012 (order 2.2); band differences the same.
  // With the vacuum's steps sized from the squeeze (Dec 21, later): 0.5660 / 0.5434 / 0.5450,
  // differences 0.023, 0.0016; largest band differences 0.023, 0.028: every band now agrees
  // across the three step scales at the level of the contact sequence's scatter (0.02, see the
  // mesh test above), so the bands are required to agree within 0.04, not to fall. With the
  // vacuum's first step sized for backward Euler's motion (a dt^2, not 1/2 a dt^2; Dec 21,
  // fifth session): 0.5693 / 0.5482 / 0.5712, differences 0.021, 0.023; largest band
  // differences 0.024, 0.023: the 1x run moved by 0.026 with its contact sequence, so the
  // thinnest band too is held to that agreement (the pyramid's four-run study below shows the
  // step's trend).
  EXPECT_LT(std::max(s.d1, s.d2), 0.04);
  EXPECT_LT(std::max(s.band_d1, s.band_d2), 0.04);
}

// The pyramid's thinnest wall, at 600 / 1200 / 2400 triangles, with the paper's creep law and
// with strain hardening (Params::plastic_hardening_ratio). Where and why (docs/simulation.md,
// "The pyramid's thinnest wall"): the thinnest faces lie 5-8 mm below the apex, on the face
// centre lines and along the ridges, and thin during the RAISE, not in the concave base corner
// (the last to touch, about 0.9 h0): a face with one corner glued near the apex and two free
// corners that the tent pulls down along the face, hovering about 1 mm above it, creeps until its
// free corners glue in the first vacuum step. A creeping face of the paper's law keeps no
// stress, so the faces at the contact line take the whole pull and the lattice's spacing sets how
// thin they get; the same on a hemisphere and with the apex and ridges rounded (4 mm), and not
// with creep off (elastic: no trend).
std::vector<WallThickness> pyramid_mesh_study(double hardening) {
  std::vector<WallThickness> runs;
  for (int n : {600, 1200, 2400}) runs.push_back(pyramid_wall(scaled_steps(n, 1.0), hardening));
  for (size_t k = 0; k < runs.size(); ++k)
    std::printf("hardening %.1f, %d triangles: thinnest 5 mm patch h/h0 %.4f, thinnest face %.4f\n", hardening,
                600 << k, runs[k].thinnest_patch, runs[k].thinnest_face);
  return runs;
}

TEST(FormingConvergence, PyramidThinnestWallConvergesInTheMeshWithHardening) {
  const char* labels[3] = {"600 triangles", "1200 triangles", "2400 triangles"};
  const std::vector<WallThickness> runs = pyramid_mesh_study(1.0);
  const Study s = compare("pyramid, mesh, hardening 1", runs, labels, std::sqrt(2.0));
  const double d1 = std::abs(runs[0].thinnest_patch - runs[1].thinnest_patch);
  const double d2 = std::abs(runs[1].thinnest_patch - runs[2].thinnest_patch);
  std::printf("thinnest patch differences %.4f, %.4f (observed order %.1f)\n", d1, d2,
              std::log(d1 / d2) / std::log(std::sqrt(2.0)));
  // Measured (Dec 21): thinnest 5 mm patch 0.7230 / 0.7071 / 0.7045 (4800 and 9600 triangles:
  // 0.7064, 0.7259), differences 0.016, 0.0026 (observed order 5.2, the second difference at the
  // level of the lattice's scatter); thinnest face 0.637 / 0.644 / 0.585 (4800, 9600: 0.661,
  // 0.641), which scatters by about 0.04 like an elastic sheet's (creep off: 0.720 / 0.684 /
  // 0.676). Largest band differences 0.038, 0.026.
  // With the gluing-squeeze refusal (max_glue_squeeze, merged after): patch 0.7666 / 0.7101 /
  // 0.7174, differences 0.057, 0.0073 (observed order 5.9); face 0.738 / 0.688 / 0.663; bands
  // (the wall's three height bands) within 0.011 and 0.023 of the next mesh. The band
  // differences no longer fall monotonically at that level, which is the lattice's scatter
  // (about 0.02-0.04, as above), so the bands are required to agree within 0.03, not to fall.
  EXPECT_LT(d2, d1);
  EXPECT_LT(d2, 0.01);
  EXPECT_GT(runs[2].thinnest_face, 0.5);
  EXPECT_LT(std::max(s.band_d1, s.band_d2), 0.03);
}

TEST(FormingConvergence, PyramidThinnestWallOfThePapersCreepLawHasNoMeshLimit) {
  // The paper's law (no hardening): the thinnest wall thins with every refinement, the single
  // face and the 5 mm patch alike. Measured: face 0.425 / 0.377 / 0.253 (and 0.191 at 4800,
  // 0.082 at 9600 triangles), patch 0.434 / 0.425 / 0.282 (4800: 0.241). This test holds that
  // trend, so that a change which makes it converge (or worse) shows up here.
  const char* labels[3] = {"600 triangles", "1200 triangles", "2400 triangles"};
  const std::vector<WallThickness> runs = pyramid_mesh_study(0.0);
  const Study s = compare("pyramid, mesh, paper's law", runs, labels, std::sqrt(2.0));
  EXPECT_LT(runs[1].thinnest_face, runs[0].thinnest_face);
  EXPECT_LT(runs[2].thinnest_face, runs[1].thinnest_face - 0.05);
  EXPECT_LT(runs[2].thinnest_patch, runs[0].thinnest_patch - 0.1);
  // The wall's lower bands converge all the same (largest band differences 0.126, 0.047).
  EXPECT_LT(s.band_d2, s.band_d1);
}

TEST(FormingConvergence, PyramidThinnestWallOfTheElasticStrainReadingHasNoMeshLimitEither) {
  // The yield test's other reading (Params::yield_on_elastic_strain = 1, Mueller and Gross's:
  // the flow stops at the yield surface, so a yielded face keeps the yield stress) is no cure:
  // it starts thicker and localises the same way. Measured (Dec 21, sixth session): face 0.5315 /
  // 0.3566 / 0.2843, patch 0.5719 / 0.3912 / 0.3846 at 1200 / 2400 / 4800 triangles (9600:
  // 0.1147, 0.3392; 19200: 0.1462, 0.2704). Margins far above the lattice's scatter (0.02-0.04).
  Params p = test::small_machine();
  p.yield_on_elastic_strain = 1;
  std::vector<WallThickness> runs;
  for (int n : {1200, 2400, 4800}) {
    runs.push_back(pyramid_wall(scaled_steps(n, 1.0), p));
    std::printf("elastic reading, %d triangles: thinnest 5 mm patch h/h0 %.4f, thinnest face %.4f\n", n,
                runs.back().thinnest_patch, runs.back().thinnest_face);
  }
  EXPECT_LT(runs[1].thinnest_face, runs[0].thinnest_face - 0.05);
  EXPECT_LT(runs[2].thinnest_face, runs[1].thinnest_face - 0.03);
  EXPECT_LT(runs[2].thinnest_patch, runs[0].thinnest_patch - 0.1);
}

TEST(FormingConvergence, PyramidThinnestWallThinsInTheRaiseNearTheApexNotInTheBaseCorner) {
  // The trace behind the analysis above (SimulationOptions::step_observer), at 1200 triangles: the
  // thinnest glued wall face lies in the upper half of the wall, its thickness at the end of the
  // raise is within 0.03 h0 of its final one (the vacuum only glues it), it had a corner glued
  // during the raise, and the faces at the concave base corner (centroid within 3 mm of the base
  // edge, below 3 mm) are the last to glue and stay far thicker. Measured: face 562 at
  // (0, -6.8, 23.7) mm, 0.3737 h0 at the end of the raise, 0.3770 at the end, a corner glued
  // 156 ms before the vacuum; base corner at least 0.796 h0, glued last, 0.49 ms into the vacuum.
  const double base = 0.06, height = 0.03, h0 = 1e-3;
  Params p = test::small_machine();
  SimulationOptions o = scaled_steps(1200, 1.0);
  Eigen::VectorXd h_end_of_raise;
  std::vector<double> glued_at_t;
  double vacuum_start = -1;
  o.step_observer = [&](const FormingStep& s) {
    if (glued_at_t.empty()) glued_at_t.assign(s.state.size(), -1);
    for (size_t v = 0; v < s.state.size(); ++v)
      if (s.state[v] == VertexState::kGlued && glued_at_t[v] < 0) glued_at_t[v] = s.t_s;
    if (std::string(s.phase) == "raise") h_end_of_raise = s.thickness_m;
    if (std::string(s.phase) == "vacuum" && vacuum_start < 0) vacuum_start = s.t_s - s.dt_s;
    return false;  // a trace: never stops the run
  };
  const FormingResult r = simulate_forming(make_pyramid_mold(base, height), p, o);
  ASSERT_TRUE(r.completed) << r.termination;
  ASSERT_EQ(h_end_of_raise.size(), r.thickness_m.size());
  int thinnest = -1;
  double base_corner_min = 1e9, base_corner_last_glue = 0, last_glue = 0;
  for (int f = 0; f < r.F.rows(); ++f) {
    if (!test::all_corners_glued(r, f)) continue;
    const Eigen::Vector3d c = test::formed_centroid(r, f);
    const double from_edge = std::abs(std::max(std::abs(c.x()), std::abs(c.y())) - base / 2);
    for (int k = 0; k < 3; ++k) last_glue = std::max(last_glue, glued_at_t[r.F(f, k)]);
    if (from_edge < 3e-3 && c.z() < 3e-3) {
      base_corner_min = std::min(base_corner_min, r.thickness_m[f] / h0);
      for (int k = 0; k < 3; ++k) base_corner_last_glue = std::max(base_corner_last_glue, glued_at_t[r.F(f, k)]);
    }
    const double u = c.z() / height;
    if (u < 0.1 || u >= 0.9 || std::max(std::abs(c.x()), std::abs(c.y())) > base / 2) continue;
    if (thinnest < 0 || r.thickness_m[f] < r.thickness_m[thinnest]) thinnest = f;
  }
  ASSERT_GE(thinnest, 0);
  const Eigen::Vector3d c = test::formed_centroid(r, thinnest);
  double first_corner_glued = 1e9;
  for (int k = 0; k < 3; ++k) first_corner_glued = std::min(first_corner_glued, glued_at_t[r.F(thinnest, k)]);
  std::printf("thinnest wall face %d at (%.1f, %.1f, %.1f) mm: %.4f h0 at the end of the raise, %.4f at the end; "
              "a corner glued %.1f ms before the vacuum; base corner at least %.4f h0, its last corner glued %.2f ms "
              "after the vacuum began (the last of all: %.2f ms)\n",
              thinnest, c.x() * 1e3, c.y() * 1e3, c.z() * 1e3, h_end_of_raise[thinnest] / h0,
              r.thickness_m[thinnest] / h0, (vacuum_start - first_corner_glued) * 1e3, base_corner_min,
              (base_corner_last_glue - vacuum_start) * 1e3, (last_glue - vacuum_start) * 1e3);
  EXPECT_GT(c.z() / height, 0.5);
  EXPECT_NEAR(h_end_of_raise[thinnest], r.thickness_m[thinnest], 0.03 * h0);
  EXPECT_LT(first_corner_glued, vacuum_start);
  EXPECT_GT(base_corner_min, r.thickness_m[thinnest] / h0 + 0.3);
  EXPECT_EQ(base_corner_last_glue, last_glue);
}

TEST(FormingConvergence, PyramidThinnestWallConvergesSlowlyInTheTimeStep) {
  const std::vector<double> scales{4.0, 2.0, 1.0, 0.5};
  std::vector<WallThickness> runs;
  for (double s : scales) runs.push_back(pyramid_wall(scaled_steps(1200, s)));
  std::vector<double> d;
  for (size_t k = 0; k + 1 < runs.size(); ++k) d.push_back(std::abs(runs[k].thinnest_band - runs[k + 1].thinnest_band));
  for (size_t k = 0; k < runs.size(); ++k)
    std::printf("pyramid, step %gx: thinnest band h/h0 %.4f, thinnest face %.4f\n", scales[k], runs[k].thinnest_band,
                runs[k].thinnest_face);
  std::printf("pyramid, step: thinnest band differences %.4f, %.4f, %.4f (observed orders %.2f, %.2f)\n", d[0], d[1],
              d[2], std::log2(d[0] / d[1]), std::log2(d[1] / d[2]));
  // Measured (Dec 21, the vacuum's steps sized from the gluing squeeze, whose limit scales with
  // the steps): thinnest band 0.6025 / 0.5349 / 0.4867 / 0.4700, differences 0.068, 0.048, 0.017
  // (observed orders 0.5, then 1.5): slow at long steps, then about first order, as backward
  // Euler is. The steps before that controller gave 0.5312 / 0.5343 / 0.4853 / 0.4700: the same
  // at 1x and 0.5x, but at 4x the long raise steps (which thicken the band) and the long vacuum
  // steps (which thin it) cancelled, and the differences did not fall (0.003, 0.049).
  EXPECT_LT(d[1], d[0]);
  EXPECT_LT(d[2], d[1]);
  EXPECT_LT(d[2], 0.025);
}

}  // namespace
}  // namespace tf::sim
