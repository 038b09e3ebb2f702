// simulate_forming end to end on a small pyramid: completes, result in the mold file's
// coordinates on the offset surface, mirror symmetric, converging as the time step shrinks.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "tf/sim/forming/contact.hpp"
#include "tf/sim/forming/forming.hpp"
#include "tf/sim/mold/example_molds.hpp"
#include "small_machine.hpp"

namespace tf::sim {
namespace {

// The example pyramid mold, moved by shift.
Mesh pyramid(double base_m, double height_m, const Eigen::Vector3d& shift) {
  Mesh m = make_pyramid_mold(base_m, height_m);
  m.V.rowwise() += shift.transpose();
  return m;
}

using test::small_machine;

int mirror_vertex(const FormingResult& r, int v, bool mx) {
  Eigen::RowVector2d t = r.flat_mm.row(v);
  (mx ? t.x() : t.y()) *= -1;
  for (int w = 0; w < r.flat_mm.rows(); ++w)
    if ((r.flat_mm.row(w) - t).norm() < 1e-6) return w;
  return -1;
}

TEST(FormingPyramid, CompletesOnTheMoldInItsFileCoordinatesAndIsSymmetric) {
  const Eigen::Vector3d shift(0.3, -0.2, 0.1);  // arbitrary file coordinates
  const Mesh mold = pyramid(0.06, 0.03, shift);
  SimulationOptions o;
  o.target_triangles = 600;
  // The step observer's running counts (a trace's cost per step): never falling, and the last
  // step's equal to the run's totals.
  int last_newton = 0, last_fresh = 0, observed = 0;
  o.step_observer = [&](const FormingStep& s) {
    EXPECT_GE(s.newton_iterations, last_newton + 1) << "step " << observed;  // every step solves
    EXPECT_GE(s.fresh_hessians, last_fresh) << "step " << observed;
    last_newton = s.newton_iterations;
    last_fresh = s.fresh_hessians;
    ++observed;
    return false;
  };
  // Progress: per phase in [0, 1] and never falling; the vacuum, which ends when all has glued
  // (well before vacuum_max_time_s), reaches 1 with the last vertex glued.
  std::map<std::string, std::vector<double>> progress;
  const FormingResult r = simulate_forming(mold, small_machine(), o, [&](std::string_view stage, double f, std::string_view) {
    progress[std::string(stage)].push_back(f);
  });
  ASSERT_TRUE(r.completed) << r.termination;
  EXPECT_EQ(r.termination, "all free vertices glued");
  for (const char* phase : {"relaxation", "raise", "vacuum"}) {
    const std::vector<double>& f = progress[phase];
    ASSERT_FALSE(f.empty()) << phase;
    for (size_t k = 0; k < f.size(); ++k) {
      EXPECT_GE(f[k], 0.0) << phase;
      EXPECT_LE(f[k], 1.0 + 1e-12) << phase;
      if (k > 0) {
        EXPECT_GE(f[k], f[k - 1]) << phase << " step " << k;
      }
    }
    EXPECT_NEAR(f.back(), 1.0, 1e-9) << phase;
  }
  ASSERT_EQ(r.phases.size(), 3u);
  int newton = 0, steps = 0;
  for (const PhaseReport& ph : r.phases) newton += ph.newton_iterations, steps += ph.steps;
  EXPECT_EQ(observed, steps);
  EXPECT_EQ(last_newton, newton);
  EXPECT_EQ(last_fresh, r.timings.fresh_hessians);
  EXPECT_GT(last_fresh, 0);
  EXPECT_NEAR(r.phases[0].simulated_time_s, 0.2, 1e-9);
  EXPECT_NEAR(r.phases[1].simulated_time_s, 0.06 / 0.1, 1e-9);  // chamber depth at 0.1 m/s
  // Every glued vertex lies on the offset surface of the mold or of the plate (z = base),
  // in the mold file's coordinates.
  // The mold in file coordinates lowered by its base height, with the plate at z = 0.
  const MoldContact mold_only(mold.V.rowwise() - Eigen::RowVector3d(0, 0, shift.z()), mold.F,
                              Eigen::Vector2d(-2, -2), Eigen::Vector2d(2, 2));
  int glued = 0, on_mold = 0;
  for (int v = 0; v < r.formed.rows(); ++v) {
    if (r.state[v] != VertexState::kGlued) continue;
    ++glued;
    const Eigen::Vector3d p = r.formed.row(v);
    const Eigen::Vector3d q = p - Eigen::Vector3d(0, 0, shift.z());  // plate of this query at z = 0
    Eigen::Vector3d cl;
    bool plate = false;
    const double d = mold_only.distance(q, 0.01, &cl, &plate);
    on_mold += !plate;
    EXPECT_LT(d, 1.0e-3) << "vertex " << v;   // within about half a (thinned) thickness
    EXPECT_GT(d, 0.05e-3) << "vertex " << v;  // and not inside
  }
  EXPECT_GT(glued, 0.9 * (r.formed.rows() - 4 * std::sqrt(r.formed.rows())));
  EXPECT_GT(on_mold, 20);
  // Mirror symmetry in x and in y of the formed sheet about the mold's axis.
  double worst = 0;
  for (int v = 0; v < r.formed.rows(); ++v)
    for (bool mx : {true, false}) {
      const int w = mirror_vertex(r, v, mx);
      ASSERT_GE(w, 0);
      Eigen::Vector3d a = r.formed.row(v).transpose() - shift, b = r.formed.row(w).transpose() - shift;
      (mx ? b.x() : b.y()) *= -1;
      worst = std::max(worst, (a - b).norm());
    }
  std::printf("largest mirror asymmetry: %.3g mm\n", worst * 1e3);
  EXPECT_LT(worst, 1e-5);
  // The thickness handed out belongs to the formed faces handed out: per face, h x formed area
  // equals h0 x the face's flat area taken from flat_mm (the output's own flat coordinates, not
  // the sheet's stored volumes); a thickness from before the last step, or in another face
  // order, fails this.
  for (int f = 0; f < r.F.rows(); ++f) {
    const Eigen::Vector3d a = r.formed.row(r.F(f, 0)), b = r.formed.row(r.F(f, 1)), cc = r.formed.row(r.F(f, 2));
    const Eigen::Vector2d fa = r.flat_mm.row(r.F(f, 0)), fb = r.flat_mm.row(r.F(f, 1)), fc = r.flat_mm.row(r.F(f, 2));
    const double flat_area = 0.5e-6 * std::abs((fb - fa).x() * (fc - fa).y() - (fb - fa).y() * (fc - fa).x());
    EXPECT_NEAR(r.thickness_m[f] * 0.5 * (b - a).cross(cc - a).norm(), 1e-3 * flat_area, 1e-9 * 1e-3 * flat_area)
        << "face " << f;
  }
}

TEST(FormingPyramid, ConvergesAsTheTimeStepShrinks) {
  const Mesh mold = pyramid(0.06, 0.03, Eigen::Vector3d::Zero());
  std::vector<Vertices> runs;
  for (double scale : {4.0, 2.0, 1.0}) {
    SimulationOptions o;
    o.target_triangles = 300;
    o.max_raise_step_m = 1e-3 * scale;
    o.max_step_vacuum_s = 1e-3 * scale;
    o.max_step_relaxation_s = 0.02 * scale;
    // The vacuum steps are set by the move bound at the vacuum's onset, not by
    // max_step_vacuum_s, so it is scaled too (otherwise the runs differ only in the raise).
    o.max_vacuum_move_spacings = 1.0 * scale;
    const FormingResult r = simulate_forming(mold, small_machine(), o);
    ASSERT_TRUE(r.completed) << r.termination;
    runs.push_back(r.formed);
  }
  const double d1 = (runs[0] - runs[2]).rowwise().norm().mean();
  const double d2 = (runs[1] - runs[2]).rowwise().norm().mean();
  std::printf("mean distance to the finest run: %.4g mm (4x step), %.4g mm (2x step)\n", d1 * 1e3, d2 * 1e3);
  // Positions do not converge in dt like an ODE's: sticky contact glues a vertex where it first
  // reaches the mold, which moves by a fraction of the lattice spacing (here 9.2 mm) with the
  // step sequence, and stays there. Measured, with every step limit scaled: 0.783 / 0.862 mm,
  // and 0.854 / 0.768 mm with the sheet started 0.5 mm higher (an experiment, Dec 21); with the
  // move bound not scaled, 0.257 / 0.249 (Dec 15) and 0.232 / 0.294 mm. So the bound is a
  // fraction of the spacing; the thickness, which matters, is studied in
  // test_forming_convergence.
  const double spacing = std::sqrt(4 * 0.1 * 0.11 / 300 / std::sqrt(3.0));
  EXPECT_LT(d1, 0.15 * spacing);
  EXPECT_LT(d2, 0.15 * spacing);
}

}  // namespace
}  // namespace tf::sim
