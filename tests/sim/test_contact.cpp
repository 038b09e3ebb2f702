// Contact against the mold and the base plate (Embree): offset surfaces, glue positions,
// no tunnelling through thin features, closest points against a brute-force reference.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tf/sim/forming/contact.hpp"

namespace tf::sim {
namespace {

// A box [-s, s]^2 x [0, hgt] as a closed mesh (outward CCW).
void box(double s, double hgt, Vertices& V, Faces& F) {
  V.resize(8, 3);
  V << -s, -s, 0, s, -s, 0, s, s, 0, -s, s, 0, -s, -s, hgt, s, -s, hgt, s, s, hgt, -s, s, hgt;
  F.resize(12, 3);
  F << 0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4, 1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7;
}

TEST(Contact, SheetLoweredOntoAPlateGluesAtTheOffsetHeightAndNothingInside) {
  // No mold, the plate only: a grid of points moving down 5 mm per step from 20 mm.
  const Vertices V(0, 3);
  const Faces F(0, 3);
  const MoldContact c(V, F, Eigen::Vector2d(-0.05, -0.05), Eigen::Vector2d(0.05, 0.05));
  const double offset = 0.5e-3;  // half of a 1 mm sheet
  int glued = 0;
  for (int i = -6; i <= 6; ++i)
    for (int j = -6; j <= 6; ++j) {
      Eigen::Vector3d p(i * 0.01, j * 0.01, 0.02);  // the outer ring lies beyond the 5 cm plate
      bool hit = false;
      for (int step = 0; step < 10 && !hit; ++step) {
        const Eigen::Vector3d q = p - Eigen::Vector3d(0, 0, 0.005);
        const ContactHit h = c.first_contact(p, q, offset);
        if (h.hit) {
          hit = true;
          EXPECT_NEAR(h.point.z(), offset, 1e-7);  // on the offset surface
          EXPECT_NEAR(h.point.x(), p.x(), 1e-9);
          EXPECT_TRUE(h.on_plate);
          EXPECT_GE(h.point.z(), offset - 1e-7);  // never inside
        }
        p = q;
      }
      const bool over_plate = std::abs(i) <= 5 && std::abs(j) <= 5;
      EXPECT_EQ(hit, over_plate) << i << " " << j;
      glued += hit;
    }
  EXPECT_EQ(glued, 121);
}

TEST(Contact, ChamberWallsCatchAVertexAtTheirPlaneWithoutTheThicknessOffset) {
  // The plate [-50, 50] mm square with its chamber walls, no mold; a 1 mm sheet (offset 0.5 mm).
  const Vertices V(0, 3);
  const Faces F(0, 3);
  const MoldContact c(V, F, Eigen::Vector2d(-0.05, -0.05), Eigen::Vector2d(0.05, 0.05), true);
  const double offset = 0.5e-3;
  // The sheet's first free ring next to the clamp edge (x = 50 mm), 0.3 mm inside, high above
  // the plate, sagging 0.1 mm: it touches nothing (with the wall's offset it glued here).
  for (double inside : {0.3e-3, 0.05e-3}) {
    const Eigen::Vector3d a(0.05 - inside, 0.01, 0.03), b = a - Eigen::Vector3d(0, 0, 1e-4);
    EXPECT_FALSE(c.first_contact(a, b, offset).hit) << inside;
    EXPECT_FALSE(c.first_contact(a, b, offset, false).hit) << inside;
    EXPECT_TRUE(std::isinf(c.distance(b, 1e-3))) << "the walls are not a surface of distance()";
  }
  // A vertex that crosses the wall's plane sticks on it, at the plane, with either glue point.
  for (bool project : {true, false}) {
    const ContactHit h = c.first_contact({0.049, 0.01, 0.03}, {0.052, 0.01, 0.029}, offset, project);
    ASSERT_TRUE(h.hit) << project;
    EXPECT_NEAR(h.point.x(), 0.05, 1e-7) << project;
    EXPECT_FALSE(h.on_plate);
  }
  // The plate keeps its offset next to a wall: lowered onto it 0.3 mm from the wall.
  const ContactHit p = c.first_contact({0.0497, 0.01, 0.002}, {0.0497, 0.01, -0.001}, offset);
  ASSERT_TRUE(p.hit);
  EXPECT_TRUE(p.on_plate);
  EXPECT_NEAR(p.point.z(), offset, 1e-7);
}

TEST(Contact, FastMotionDoesNotTunnelThroughAThinWall) {
  // A 0.2 mm thick wall, a point crossing it at 50 mm per step.
  Vertices V;
  Faces F;
  box(0.03, 0.05, V, F);
  V.col(0) *= 0.1 / 30;  // x extent +-0.1 mm
  const MoldContact c(V, F, Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero());
  const ContactHit h = c.first_contact({-0.025, 0.0, 0.025}, {0.025, 0.0, 0.025}, 0.5e-3);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.point.x(), -0.1e-3 - 0.5e-3, 1e-7);  // stops on the offset surface before the wall
  EXPECT_FALSE(h.on_plate);
  EXPECT_NEAR(h.fraction, (0.025 - 0.6e-3) / 0.05, 1e-6);
  // A segment that passes beside the wall does not touch it.
  EXPECT_FALSE(c.first_contact({-0.025, 0.04, 0.025}, {0.025, 0.04, 0.025}, 0.5e-3).hit);
}

TEST(Contact, ObliqueApproachStopsAtTheOffsetDistance) {
  Vertices V;
  Faces F;
  box(0.02, 0.02, V, F);
  const MoldContact c(V, F, Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero());
  // Toward the top face (z = 0.02) at 45 degrees.
  const Eigen::Vector3d a(0, 0, 0.03), b(0.01, 0, 0.015);
  const ContactHit h = c.first_contact(a, b, 1e-3);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.point.z(), 0.021, 1e-6);
  // Parallel motion inside the offset band is caught by the end-point test.
  const ContactHit p = c.first_contact({-0.01, 0, 0.0205}, {0.01, 0, 0.0205}, 1e-3);
  ASSERT_TRUE(p.hit);
  EXPECT_NEAR(p.point.z(), 0.021, 1e-6);
  // Far above: no contact.
  EXPECT_FALSE(c.first_contact({0, 0, 0.05}, {0.001, 0, 0.04}, 1e-3).hit);
}

TEST(Contact, DistanceMatchesBruteForce) {
  Vertices V;
  Faces F;
  box(0.02, 0.03, V, F);
  const MoldContact c(V, F, Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.04, 0.05);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d p(u(rng), u(rng), u(rng));
    double best = 1e9;
    for (int f = 0; f < F.rows(); ++f)
      best = std::min(best, (closest_point_on_triangle(p, V.row(F(f, 0)).transpose(), V.row(F(f, 1)).transpose(),
                                                        V.row(F(f, 2)).transpose()) -
                             p)
                                .norm());
    const double d = c.distance(p, 1.0);
    EXPECT_NEAR(d, best, 1e-9);
    if (best > 0.005) {
      EXPECT_TRUE(std::isinf(c.distance(p, 0.5 * best)));
    }
  }
}

TEST(Contact, ClosestPointOnTriangleRegions) {
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  EXPECT_TRUE(closest_point_on_triangle({0.2, 0.2, 1}, a, b, c).isApprox(Eigen::Vector3d(0.2, 0.2, 0)));
  EXPECT_TRUE(closest_point_on_triangle({-1, -1, 0}, a, b, c).isApprox(a));
  EXPECT_TRUE(closest_point_on_triangle({2, -0.5, 0}, a, b, c).isApprox(b));
  EXPECT_TRUE(closest_point_on_triangle({0.5, -1, 0}, a, b, c).isApprox(Eigen::Vector3d(0.5, 0, 0)));
  EXPECT_TRUE(closest_point_on_triangle({1, 1, 0}, a, b, c).isApprox(Eigen::Vector3d(0.5, 0.5, 0)));
}

}  // namespace
}  // namespace tf::sim

namespace tf::sim {
namespace {
// Issue 9: the ray picks the surface, the glue point is the end position's projection onto
// its offset (on the side the vertex came from); gluing at the path's crossing is kept as an
// option. An oblique path onto the plate: the crossing is at x = 0.01 * (0.01 - d) / 0.012,
// the projection at the end point's x.
TEST(ContactProjection, GluesAtTheProjectionOfTheEndPositionOntoTheOffsetSurface) {
  Vertices V(0, 3);
  Faces F(0, 3);
  const MoldContact c(V, F, Eigen::Vector2d(-1, -1), Eigen::Vector2d(1, 1));
  const double d = 0.5e-3;
  const Eigen::Vector3d a(0, 0, 0.01), b(0.01, 0.003, -0.002);
  const ContactHit proj = c.first_contact(a, b, d, true);
  ASSERT_TRUE(proj.hit);
  EXPECT_NEAR(proj.point.x(), 0.01, 1e-9);
  EXPECT_NEAR(proj.point.y(), 0.003, 1e-9);
  EXPECT_NEAR(proj.point.z(), d, 1e-9);
  const ContactHit path = c.first_contact(a, b, d, false);
  ASSERT_TRUE(path.hit);
  EXPECT_NEAR(path.point.z(), d, 1e-6);
  EXPECT_NEAR(path.point.x(), 0.01 * (0.01 - d) / 0.012, 1e-6);
}

// A wall thinner than the offset, crossed at speed: the projection must land on the offset of
// the face the vertex approached, not on the far face.
TEST(ContactProjection, ThinWallProjectionStaysOnTheApproachSide) {
  // A closed slab 0.2 mm thick, x in [0, 0.2 mm], outward oriented.
  Vertices V(8, 3);
  const double t = 0.2e-3, h = 0.05;
  V << 0, -h, -h, t, -h, -h, t, h, -h, 0, h, -h, 0, -h, h, t, -h, h, t, h, h, 0, h, h;
  Faces F(12, 3);
  F << 0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4, 1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7;
  const MoldContact c(V, F, Eigen::Vector2d(0, 0), Eigen::Vector2d(0, 0));
  const double d = 0.5e-3;
  const ContactHit hit = c.first_contact(Eigen::Vector3d(-0.02, 0.001, 0.002), Eigen::Vector3d(0.03, 0.002, 0.002), d, true);
  ASSERT_TRUE(hit.hit);
  EXPECT_NEAR(hit.point.x(), -d, 1e-9) << "glued on the approach side's offset";
  EXPECT_NEAR(hit.point.y(), 0.002, 1e-9);
}
}  // namespace
}  // namespace tf::sim
