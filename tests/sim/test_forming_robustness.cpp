// What keeps the forming simulation on its feet on molds with undercuts and folds: the
// admissible-step constraint (no collapsed or inverted triangles), the vacuum's activity mask
// (no pull on turned-over patches), the ray query behind it, and, end to end, the Debian duck
// (a model with overhangs at the head, beak and tail), where the vacuum phase used to blow
// vertices out of the machine.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>

#include "energy_test_support.hpp"
#include "tf/sim/forming/admissible_step.hpp"
#include "tf/sim/forming/contact.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/forming/external_energy.hpp"
#include "tf/sim/forming/forming.hpp"
#include "tf/sim/mesh/mesh_io.hpp"
#include "tf/sim/mesh/placement.hpp"
#include "tf/sim/forming/thickness_map.hpp"

using namespace tf::sim;
using namespace tf::sim::test;

TEST(AdmissibleStep, RigidMotionAndStretchAreAdmissibleCollapseAndInversionAreNot) {
  Sheet s = grid_sheet(3, 3, 0.01, 1e-3);
  const Eigen::VectorXd x0 = flatten(s.X_flat);
  AdmissibleStep term(s, 0.05);
  term.reset(x0);
  EXPECT_EQ(term.evaluate(x0, nullptr, nullptr, false), 0.0);
  // A rigid motion that turns the normals by less than 90 degrees, and a stretch.
  EXPECT_EQ(term.evaluate(rigidly_moved(x0, some_rotation(1.2, {1, 0.3, 0}), {0.1, 0, 0.2}), nullptr, nullptr, false), 0.0);
  Eigen::VectorXd stretched = x0;
  for (int v = 0; v < s.num_vertices(); ++v) stretched[3 * v] *= 3;
  EXPECT_EQ(term.evaluate(stretched, nullptr, nullptr, false), 0.0);
  // Collapse: a free vertex moved onto the line through two neighbours shrinks a triangle's
  // area below 5 %; moved across it, the triangle inverts.
  int f = 0;
  while (s.state[s.F(f, 0)] != VertexState::kFree && s.state[s.F(f, 1)] != VertexState::kFree &&
         s.state[s.F(f, 2)] != VertexState::kFree)
    ++f;
  int k = 0;
  while (s.state[s.F(f, k)] != VertexState::kFree) ++k;
  const int v = s.F(f, k), a = s.F(f, (k + 1) % 3), b = s.F(f, (k + 2) % 3);
  const Eigen::Vector3d pa = x0.segment<3>(3 * a), pb = x0.segment<3>(3 * b), pv = x0.segment<3>(3 * v);
  const Eigen::Vector3d mid = 0.5 * (pa + pb);
  for (double t : {0.97, 1.5}) {  // 3 % of the height left; past the edge
    Eigen::VectorXd x = x0;
    x.segment<3>(3 * v) = pv + t * (mid - pv);
    EXPECT_FALSE(term.face_admissible(f, x)) << t;
    EXPECT_TRUE(std::isinf(term.evaluate(x, nullptr, nullptr, false))) << t;
  }
  Eigen::VectorXd x = x0;
  x.segment<3>(3 * v) = pv + 0.9 * (mid - pv);  // 10 % of the area left: admissible
  EXPECT_TRUE(term.face_admissible(f, x));
  // Triangles without a free corner are prescribed: not the solver's concern.
  Sheet fixed = s;
  for (auto& st : fixed.state) st = VertexState::kGlued;
  AdmissibleStep prescribed(fixed, 0.05);
  prescribed.reset(x0);
  x.segment<3>(3 * v) = pv + 1.5 * (mid - pv);
  EXPECT_EQ(prescribed.evaluate(x, nullptr, nullptr, false), 0.0);
  EXPECT_THROW(AdmissibleStep(s, 0.0), Error);
  EXPECT_THROW(AdmissibleStep(s, std::nan("")), Error);
}

TEST(VacuumActivity, InactiveVerticesFeelNothingAndActiveOnesKeepTheirClosedRingForce) {
  Sheet s = grid_sheet(5, 5, 0.01, 1e-3);
  const double p = 7e4;
  const Eigen::VectorXd x = perturbed(s, 3e-3, 7), frozen = perturbed(s, 3e-3, 8);
  std::vector<char> active(s.num_vertices(), 1);
  for (int v = 0; v < s.num_vertices(); v += 3) active[v] = 0;
  VacuumEnergy masked(s, p, Eigen::Vector3d(0.01, -0.02, -0.1));
  masked.set_active(active, frozen);
  // The masked energy is p V with the inactive corners at their frozen positions: its
  // gradient and Hessian against central differences.
  const FdErrors err = finite_difference_errors(masked, x, 1e-7);
  EXPECT_LT(err.gradient, 1e-6);
  EXPECT_LT(err.hessian, 1e-6);
  const Eigen::VectorXd g = gradient(masked, x);
  // The force on an active interior vertex is p/6 sum over its ring of (y_j x y_k) with the
  // ring's corners where the term sees them: independent of the cone's apex o.
  VacuumEnergy other_apex(s, p, Eigen::Vector3d(-0.3, 0.2, 0.4));
  other_apex.set_active(active, frozen);
  const Eigen::VectorXd g2 = gradient(other_apex, x);
  for (int v = 0; v < s.num_vertices(); ++v) {
    if (!active[v]) {
      EXPECT_EQ(g.segment<3>(3 * v).norm(), 0.0) << v;
    } else if (s.state[v] == VertexState::kFree) {
      EXPECT_LT((g.segment<3>(3 * v) - g2.segment<3>(3 * v)).norm(), 1e-9 * g.segment<3>(3 * v).norm() + 1e-12) << v;
    }
  }
  // With the frozen positions equal to x the mask changes nothing at active vertices.
  VacuumEnergy plain(s, p, Eigen::Vector3d(0.01, -0.02, -0.1));
  VacuumEnergy same(s, p, Eigen::Vector3d(0.01, -0.02, -0.1));
  same.set_active(active, x);
  const Eigen::VectorXd gp = gradient(plain, x), gs = gradient(same, x);
  for (int v = 0; v < s.num_vertices(); ++v)
    if (active[v]) {
      EXPECT_LT((gp.segment<3>(3 * v) - gs.segment<3>(3 * v)).norm(), 1e-12) << v;
    }
  EXPECT_THROW(masked.set_active(std::vector<char>(3, 1), frozen), Error);
}

TEST(MoldContactRay, FindsWhichSideOfTheSheetTheMoldIsOn) {
  // A 20 mm cube on a plate 200 mm wide.
  Vertices V(8, 3);
  V << -0.01, -0.01, 0, 0.01, -0.01, 0, 0.01, 0.01, 0, -0.01, 0.01, 0, -0.01, -0.01, 0.02, 0.01, -0.01, 0.02,
      0.01, 0.01, 0.02, -0.01, 0.01, 0.02;
  Faces F(12, 3);
  F << 0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4, 1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7;
  const MoldContact c(V, F, {-0.1, -0.1}, {0.1, 0.1}, /*chamber_walls=*/true);
  const Eigen::Vector3d above(0, 0, 0.05), beside(0.03, 0, 0.01);
  EXPECT_TRUE(c.ray_hits(above, {0, 0, -1}, 1.0));          // the cube's top
  EXPECT_FALSE(c.ray_hits(above, {0, 0, 1}, 1.0));          // open sky
  EXPECT_FALSE(c.ray_hits(above, {0, 0, -1}, 0.02));        // beyond max_distance
  EXPECT_TRUE(c.ray_hits(beside, {-1, 0, 0}, 1.0));         // the cube's side
  EXPECT_FALSE(c.ray_hits(beside, {1, 0, 0}, 1.0));         // parallel to the plate, into the wall
  EXPECT_TRUE(c.ray_hits(beside, {1, 0, -0.2}, 1.0));       // down onto the plate at x = 80 mm
  EXPECT_FALSE(c.ray_hits(beside, {1, 0, -0.05}, 1.0));     // the plate only at x = 230 mm: the wall first
  EXPECT_FALSE(c.ray_hits(beside, {0, 0, 0}, 1.0));         // no direction
  // The walls hold the sheet in the box: a vertex driven through one sticks to it, at the
  // wall's plane (the walls take no thickness offset, contact.hpp).
  const ContactHit h = c.first_contact({0.09, 0, 0.05}, {0.13, 0, 0.05}, 5e-4);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.point.x(), 0.1, 1e-6);
  EXPECT_FALSE(h.on_plate);
}

// End to end on a model with overhangs: the run ends in the vacuum phase, every vertex stays
// inside the machine, and thicknesses stay physical (volume is conserved per face, so a
// collapsed or exploded triangle shows as an extreme thickness).
TEST(FormingDuck, VacuumPhaseEndsWithTheSheetInTheMachine) {
  const std::filesystem::path duck = "/usr/share/assimp/models/Collada/duck.dae";
  if (!std::filesystem::exists(duck)) GTEST_SKIP() << duck << " not installed (Debian package assimp-testmodels)";
  Mesh mold = load_model(duck.string());
  PlacementOptions po;
  po.up = "y";
  po.fit_m = 0.12;
  place_on_platform(mold, po);
  Params p;
  SimulationOptions o;
  o.target_triangles = 3000;  // where the vacuum phase used to diverge (t = 2.56 s, a face blown to 1e8 mm)
  const FormingResult r = simulate_forming(mold, p, o);
  ASSERT_TRUE(r.completed) << r.termination;
  EXPECT_EQ(r.phases.size(), 3u);
  const double W = p.sheet_width_mm * 1e-3, L = p.sheet_length_mm * 1e-3;
  const Eigen::Vector3d lo = mold.V.colwise().minCoeff(), hi = mold.V.colwise().maxCoeff();
  for (Eigen::Index v = 0; v < r.formed.rows(); ++v) {
    EXPECT_LE(std::abs(r.formed(v, 0) - 0.5 * (lo.x() + hi.x())), W) << v;
    EXPECT_LE(std::abs(r.formed(v, 1) - 0.5 * (lo.y() + hi.y())), L) << v;
    EXPECT_GE(r.formed(v, 2), lo.z() - 0.01) << v;
    EXPECT_LE(r.formed(v, 2), lo.z() + p.chamber_depth_mm * 1e-3 + 0.01) << v;
  }
  // No crushed face: the vacuum pulled free vertices around the mold's convex shoulders onto
  // their glued neighbours and froze faces up to 4.8 h0 thick (issue 9); the compression
  // barrier resists from 1.5 h0 and holds them below 2 h0 (measured 1.66 h0, Dec 21). A sheet
  // drawn over a mold is stretched almost everywhere; what thickening a real sheet shows is in
  // webs and folds, and not by a factor of 2.
  EXPECT_LT(r.thickness_m.maxCoeff(), 2 * p.sheet_thickness_mm * 1e-3);
  // Thinner than 1 um: an exploded triangle. Not tightened: the thinnest bands (0.027 mm
  // without the barrier, 0.006 mm with it, Dec 21) are the material's localisation at the
  // mesh's scale, still open (docs/simulation.md, open items).
  EXPECT_GT(r.thickness_m.minCoeff(), 1e-3 * 1e-3);
  std::printf("duck at %d triangles: %s; thickness %.3f to %.3f mm\n", static_cast<int>(r.F.rows()),
              r.termination.c_str(), r.thickness_m.minCoeff() * 1e3, r.thickness_m.maxCoeff() * 1e3);
}

TEST(ThicknessScale, OneCrushedFaceDoesNotStretchTheBar) {
  Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(1000, 0.2e-3, 1.0e-3);
  ThicknessScale plain = thickness_scale(t);
  EXPECT_DOUBLE_EQ(plain.min_mm, 0.2);
  EXPECT_DOUBLE_EQ(plain.top_mm, 1.0);
  EXPECT_EQ(plain.clipped_faces, 0);
  t[500] = 13e-3;  // a crushed glued triangle
  const ThicknessScale sc = thickness_scale(t);
  EXPECT_DOUBLE_EQ(sc.max_mm, 13.0);
  EXPECT_LT(sc.top_mm, 1.0 + 1e-12);
  EXPECT_GT(sc.top_mm, 0.99);
  EXPECT_GE(sc.clipped_faces, 1);
  EXPECT_LE(sc.clipped_faces, 6);
  EXPECT_DOUBLE_EQ(sc.min_mm, 0.2);  // thin spots are never clipped
}

// Issue 10: a vacuum too weak to pull the draped sheet onto the mold leaves most of it free.
// The phase must end once no vertex has glued for the stall time, with the reason, not at
// vacuum_max_time_s, also when far more than 1 % of the sheet is still free.
TEST(FormingStall, AStalledContactFrontEndsTheVacuumPhaseWithTheReason) {
  Mesh mold;
  mold.V.resize(5, 3);
  mold.V << -0.03, -0.03, 0, 0.03, -0.03, 0, 0.03, 0.03, 0, -0.03, 0.03, 0, 0, 0, 0.03;
  mold.F.resize(6, 3);
  mold.F << 0, 1, 4, 1, 2, 4, 2, 3, 4, 3, 0, 4, 0, 2, 1, 0, 3, 2;
  Params p;
  p.sheet_width_mm = 120;
  p.sheet_length_mm = 130;
  p.chamber_depth_mm = 60;
  p.relaxation_time_s = 0.1;
  p.vacuum_pressure_kpa = 0.2;  // against Y h = 2750 N/m: the sheet barely moves
  p.vacuum_max_time_s = 5;
  SimulationOptions o;
  o.target_triangles = 300;
  o.vacuum_stall_crossings = 5;
  const double stall = vacuum_stall_time_s(p, o);
  EXPECT_NEAR(stall, 5 * std::sqrt(2 * 0.06 * 1330 * 1e-3 / 200), 1e-12);
  const FormingResult r = simulate_forming(mold, p, o);
  ASSERT_TRUE(r.completed) << r.termination;
  int free = 0;
  for (auto s : r.state) free += s == VertexState::kFree;
  EXPECT_GT(100 * free, static_cast<int>(r.state.size())) << "the case must leave more than 1 % free";
  EXPECT_EQ(r.termination.rfind("the contact front stalled: " + std::to_string(free) + " of ", 0), 0u)
      << r.termination;
  ASSERT_EQ(r.phases.size(), 3u);
  EXPECT_GE(r.phases[2].simulated_time_s, stall - 1e-9);
  // The stall clock restarts at each gluing; the phase ends within seconds, not at 5 s.
  EXPECT_LT(r.phases[2].simulated_time_s, 1.0) << "ended by the stall, not at vacuum_max_time_s";
  EXPECT_FALSE(r.warnings.empty());
}
