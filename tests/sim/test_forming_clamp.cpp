// The sheet along the clamp frame (issue 9): the frame holds the sheet's border and the vacuum
// draws the free sheet onto the platen; nothing presses it thicker than it started.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "tf/sim/forming/forming.hpp"
#include "tf/sim/forming/sheet_mesh.hpp"
#include "tf/sim/mold/example_molds.hpp"
#include "small_machine.hpp"

namespace tf::sim {
namespace {

// How far a point of the flat sheet (mm, sheet centre at the origin) lies inside the clamp
// frame's inner edge, where the free sheet begins and the chamber walls stand (mm).
double inside_frame_edge_mm(const Params& p, double x_mm, double y_mm) {
  return std::min(0.5 * (p.sheet_width_mm - 2 * p.clamp_overlap_mm) - std::abs(x_mm),
                  0.5 * (p.sheet_length_mm - 2 * p.clamp_overlap_mm) - std::abs(y_mm));
}

// The free sheet's nearest vertex to the clamp frame's inner edge (mm) in the lattice of
// `triangles` triangles.
double first_free_ring_mm(const Params& p, int triangles) {
  const Sheet sheet = make_sheet(p, triangles);
  double d = 1e9;
  for (int v = 0; v < sheet.num_vertices(); ++v)
    if (sheet.state[v] == VertexState::kFree)
      d = std::min(d, inside_frame_edge_mm(p, 1e3 * sheet.X_flat(v, 0), 1e3 * sheet.X_flat(v, 1)));
  return d;
}

TEST(FormingClamp, AFreeRingCloserToTheFrameThanHalfTheThicknessRelaxesWithoutTouchingTheWalls) {
  // A lattice whose first free ring lies within h/2 of the frame's inner edge, where the
  // chamber walls stand: the relaxation (the sheet at rest, far above the mold) touches
  // nothing and takes its one step. Before the walls lost their thickness offset (contact.hpp)
  // that ring glued to the walls at t = 0 and the step was refused down to the smallest one.
  // Half the small machine (a 60 x 65 mm sheet, a 40 x 45 mm window), where lattices of a few
  // thousand triangles come that close (the small machine's first comes at 28800 triangles).
  Params p = test::small_machine();
  p.sheet_width_mm = 60;
  p.sheet_length_mm = 65;
  p.chamber_depth_mm = 30;
  int triangles = 0;
  double ring = 0;
  for (int n = 1000; n <= 8000 && !triangles; n += 100) {
    ring = first_free_ring_mm(p, n);
    if (ring > 0 && ring < 0.4 * p.sheet_thickness_mm) triangles = n;  // well within h/2
  }
  ASSERT_GT(triangles, 0) << "no lattice from 1000 to 8000 triangles puts a free vertex within h/2 of the frame";
  std::printf("%d triangles: the first free ring %.3f mm from the frame's inner edge\n", triangles, ring);
  SimulationOptions o;
  o.target_triangles = triangles;
  o.step_observer = [](const FormingStep& s) { return std::string(s.phase) != "relaxation"; };
  const FormingResult r = simulate_forming(make_pyramid_mold(0.03, 0.015), p, o);
  ASSERT_GE(r.phases.size(), 1u);
  EXPECT_EQ(r.phases[0].steps, static_cast<int>(std::ceil(p.relaxation_time_s / o.max_step_relaxation_s - 1e-9)));
  EXPECT_EQ(r.timings.rejected_steps, 0);
  EXPECT_EQ(r.timings.collapse_refusals, 0);
  int glued = 0;
  for (VertexState st : r.state) glued += st == VertexState::kGlued;
  // The observer stopped the run after the raise's first step, long before the mold arrives.
  EXPECT_EQ(glued, 0);
}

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
  FrameBand b;
  for (int f = 0; f < r.F.rows(); ++f) {
    bool clamped = false;
    double edge_dist = 1e9;
    for (int k = 0; k < 3; ++k) {
      const int v = r.F(f, k);
      clamped |= r.state[v] == VertexState::kClamped;
      edge_dist = std::min(edge_dist, inside_frame_edge_mm(p, r.flat_mm(v, 0), r.flat_mm(v, 1)));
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
