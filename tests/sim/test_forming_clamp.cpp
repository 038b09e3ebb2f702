// The sheet along the clamp frame (issue 9): the frame holds the sheet's border and the vacuum
// draws the free sheet onto the platen; nothing presses it thicker than it started.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "tf/sim/forming/forming.hpp"
#include "tf/sim/mold/example_molds.hpp"
#include "small_machine.hpp"

namespace tf::sim {
namespace {


struct FrameBand {
  double max_h_mm = 0;   // thickest face with a clamped corner
  double max_near_mm = 0;  // thickest face within 15 mm of the frame's inner edge (flat sheet)
};

FrameBand frame_band(double final_height_mm, int triangles) {
  Params p = test::small_machine();
  p.mold_final_height_mm = final_height_mm;
  SimulationOptions o;
  o.target_triangles = triangles;
  const FormingResult r = simulate_forming(make_pyramid_mold(0.06, 0.03), p, o);
  EXPECT_TRUE(r.completed) << r.termination;
  const double hx = 0.5 * (p.sheet_width_mm - 2 * p.clamp_overlap_mm), hy = 0.5 * (p.sheet_length_mm - 2 * p.clamp_overlap_mm);
  FrameBand b;
  for (int f = 0; f < r.F.rows(); ++f) {
    bool clamped = false;
    double edge_dist = 1e9;
    for (int k = 0; k < 3; ++k) {
      const int v = r.F(f, k);
      clamped |= r.state[v] == VertexState::kClamped;
      edge_dist = std::min({edge_dist, hx - std::abs(r.flat_mm(v, 0)), hy - std::abs(r.flat_mm(v, 1))});
    }
    const double h = r.thickness_m[f] * 1e3;
    if (clamped) b.max_h_mm = std::max(b.max_h_mm, h);
    if (edge_dist < 15) b.max_near_mm = std::max(b.max_near_mm, h);
  }
  std::printf("final height %.1f mm, %d triangles: %s; frame band max %.4f mm, within 15 mm %.4f mm\n", final_height_mm,
              static_cast<int>(r.F.rows()), r.termination.c_str(), b.max_h_mm, b.max_near_mm);
  return b;
}

}  // namespace

// The platform rises flush with the clamp plane (mold_final_height_mm = 0, the default) under
// the sagged sheet. Measured (Dec 21; the thickest face with a clamped corner / within 15 mm of
// the frame): 1.1215 / 1.1215 mm at 620 triangles, 0.9998 / 1.0048 at 1260, 0.9835 / 0.9969 at
// 2520: the band thicker than h0 seen at 600 triangles is the coarse lattice's and is gone by
// 1200. (With the platen stopping below the clamp plane, -2 / -5 mm at 1260 triangles: 1.0602 mm,
// and 1.0099 mm with 28 vertices in webs at the corners; docs/simulation.md.)
TEST(FormingClamp, NoBandAlongTheFrameIsThickerThanTheSheetWasOnceTheMeshResolvesIt) {
  for (int triangles : {1200, 2400}) {
    const FrameBand b = frame_band(0.0, triangles);
    EXPECT_LE(b.max_h_mm, 1.01) << triangles;
    EXPECT_LE(b.max_near_mm, 1.01) << triangles;
  }
}

}  // namespace tf::sim
