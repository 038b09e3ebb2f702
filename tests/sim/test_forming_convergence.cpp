// Convergence of what the forming simulation is used for, the formed wall thickness, on coarse
// meshes (each run a few seconds): in the mesh, at three resolutions, and in the time step, at
// three scales of every step limit (relaxation, raise, vacuum step and the vacuum move bound
// together), on the conical cavity of test_forming_cone and the pyramid of test_forming_pyramid.
// What converges and what does not yet is stated at each test with the measured figures.
// The quantities are band medians of h/h0 on the walls (a single crushed or torn face cannot
// move them) and the thinnest band; the single thinnest face is printed but not required to
// converge (it localises at the mesh's scale, docs/simulation.md). Observed orders are printed
// and stated in docs/simulation.md.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "cone_mold.hpp"
#include "tf/sim/forming/forming.hpp"
#include "tf/sim/mold/example_molds.hpp"

namespace tf::sim {
namespace {

struct WallThickness {
  std::vector<double> bands;  // h/h0 medians
  double thinnest_band = 0;
  double thinnest_face = 0;
};

SimulationOptions scaled_steps(int triangles, double scale) {
  SimulationOptions o;
  o.target_triangles = triangles;
  o.max_step_relaxation_s = 0.02 * scale;
  o.max_raise_step_m = 1e-3 * scale;
  o.max_step_vacuum_s = 1e-3 * scale;
  o.max_vacuum_move_spacings = 1.0 * scale;  // else it, not the step limit, sets the vacuum steps
  return o;
}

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


// Faces glued to the pyramid's walls (all corners glued, centroid over the base and above
// 10 % of the height), in three height bands up to 90 %.
WallThickness pyramid_wall(const SimulationOptions& o) {
  const double base = 0.06, height = 0.03;
  Params p;
  p.sheet_width_mm = 120;
  p.sheet_length_mm = 130;
  p.chamber_depth_mm = 60;
  p.relaxation_time_s = 0.2;
  const FormingResult r = simulate_forming(make_pyramid_mold(base, height), p, o);
  EXPECT_TRUE(r.completed) << r.termination;
  const int bins = 3;
  std::vector<std::vector<double>> band(bins);
  WallThickness t;
  t.thinnest_face = 1e9;
  for (int f = 0; f < r.F.rows(); ++f) {
    const bool glued = test::all_corners_glued(r, f);
    const Eigen::Vector3d c = test::formed_centroid(r, f);
    const double u = c.z() / height;
    if (!glued || u < 0.1 || u >= 0.9 || std::max(std::abs(c.x()), std::abs(c.y())) > base / 2) continue;
    const double h = r.thickness_m[f] / (p.sheet_thickness_mm * 1e-3);
    band[static_cast<int>((u - 0.1) / 0.8 * bins)].push_back(h);
    t.thinnest_face = std::min(t.thinnest_face, h);
  }
  for (auto& b : band) t.bands.push_back(test::median_of(b));
  t.thinnest_band = *std::min_element(t.bands.begin(), t.bands.end());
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

TEST(FormingConvergence, ConeThinnestWallConvergesInTheTimeStep) {
  const char* labels[3] = {"4x steps", "2x steps", "1x steps"};
  std::vector<WallThickness> runs;
  for (double s : {4.0, 2.0, 1.0}) runs.push_back(cone_wall(scaled_steps(1200, s)));
  const Study s = compare("cone, step", runs, labels, 2.0);
  // Measured: thinnest band 0.5794 / 0.5071 / 0.4966, differences 0.0724, 0.0105 (observed
  // order 2.8); largest band differences 0.086, 0.029. With the gluing-squeeze refusal (Dec 21):
  // 0.5952 / 0.5393 / 0.5268, differences 0.056, 0.012 (order 2.2); band differences the same.
  EXPECT_LT(s.d2, s.d1);
  EXPECT_LT(s.d2, 0.02);
  EXPECT_LT(s.band_d2, s.band_d1);
}

TEST(FormingConvergence, PyramidWallBandsConvergeInTheMeshButNotYetTheThinnest) {
  const char* labels[3] = {"600 triangles", "1200 triangles", "2400 triangles"};
  std::vector<WallThickness> runs;
  for (int n : {600, 1200, 2400}) runs.push_back(pyramid_wall(scaled_steps(n, 1.0)));
  const Study s = compare("pyramid, mesh", runs, labels, std::sqrt(2.0));
  // Measured: thinnest band (the top one, by the apex) 0.5165 / 0.4903 / 0.4529, differences
  // 0.026, 0.037: NOT converging at these resolutions, the top band thins as the mesh is
  // refined, and the thinnest single face more so (0.43, 0.38, 0.25: it localises at the
  // mesh's scale, issue 9). The lower bands do converge: largest band differences 0.126, 0.047.
  // With the gluing-squeeze refusal (Dec 21): thinnest band 0.5133 / 0.4854 / 0.4649,
  // differences 0.028, 0.021 (now falling, observed order 0.9), thinnest face 0.43 / 0.37 /
  // 0.26 (still localising); largest band differences 0.140, 0.021.
  // Required: the band differences fall, and the thinnest band moves less than 0.06.
  EXPECT_LT(s.band_d2, s.band_d1);
  EXPECT_LT(s.d2, 0.06);
}

TEST(FormingConvergence, PyramidThinnestWallApproachesSlowlyInTheTimeStep) {
  const char* labels[3] = {"4x steps", "2x steps", "1x steps"};
  std::vector<WallThickness> runs;
  for (double s : {4.0, 2.0, 1.0}) runs.push_back(pyramid_wall(scaled_steps(1200, s)));
  const Study s = compare("pyramid, step", runs, labels, 2.0);
  // Measured: thinnest band 0.6596 / 0.5572 / 0.4903, differences 0.102, 0.067 (observed order
  // 0.6, slower than first). With the gluing-squeeze refusal (SimulationOptions::
  // max_glue_squeeze, Dec 21) 0.5241 / 0.5344 / 0.4854: the coarser runs are 0.039 and 0.049
  // from the finest (0.17-0.19 and 0.067 before: at long steps gluing had squeezed the walls
  // thicker), but the differences no longer fall (0.010, 0.049), so no order is observable;
  // the thinnest wall is not yet converged in the step (docs/simulation.md, open items).
  // Required: both coarser runs within 0.06 h0 of the finest.
  (void)s;
  EXPECT_LT(std::abs(runs[0].thinnest_band - runs[2].thinnest_band), 0.06);
  EXPECT_LT(std::abs(runs[1].thinnest_band - runs[2].thinnest_band), 0.06);
}

}  // namespace
}  // namespace tf::sim
