// Placement on the platform and the sheet-fit check, against hand-computed numbers.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <limits>

#include "tf/sim/error.hpp"
#include "tf/sim/mold/example_molds.hpp"
#include "tf/sim/mesh/placement.hpp"

using namespace tf::sim;

namespace {

Mesh offset_box(double sx, double sy, double sz, Eigen::Vector3d origin) {
  Mesh m = make_pyramid_mold(1.0, 1.0);  // any closed mesh; rescale its vertices to a box-bounded shape
  m.V.col(0) = (m.V.col(0).array() + 0.5) * sx + origin.x();
  m.V.col(1) = (m.V.col(1).array() + 0.5) * sy + origin.y();
  m.V.col(2) = m.V.col(2).array() * sz + origin.z();
  return m;
}

}  // namespace

TEST(Placement, BaseAtZeroAndCentred) {
  Mesh m = offset_box(0.03, 0.05, 0.02, {0.1, -0.2, 0.7});
  const Placement p = place_on_platform(m, {});
  EXPECT_DOUBLE_EQ(p.scale, 1.0);
  const Bounds b = bounds(m.V);
  EXPECT_NEAR(b.min.z(), 0.0, 1e-15);
  EXPECT_NEAR(b.min.x() + b.max.x(), 0.0, 1e-15);
  EXPECT_NEAR(b.min.y() + b.max.y(), 0.0, 1e-15);
  EXPECT_NEAR(b.size().x(), 0.03, 1e-15);
  EXPECT_NEAR(b.size().y(), 0.05, 1e-15);
  EXPECT_NEAR(b.size().z(), 0.02, 1e-15);
}

TEST(Placement, FitScalesLargestHorizontalExtentExactly) {
  Mesh m = offset_box(0.03, 0.05, 0.02, {0.1, -0.2, 0.7});
  const Placement p = place_on_platform(m, {.up = "z", .fit_m = 0.2});
  EXPECT_DOUBLE_EQ(p.scale, 4.0);
  const Bounds b = bounds(m.V);
  EXPECT_DOUBLE_EQ(b.size().y(), 0.2);
  EXPECT_NEAR(b.size().x(), 0.12, 1e-15);
  EXPECT_NEAR(b.size().z(), 0.08, 1e-15);
  EXPECT_NEAR(b.min.z(), 0.0, 1e-15);
}

TEST(Placement, FitAlongAGivenAxis) {
  Mesh m = offset_box(0.03, 0.05, 0.02, {0, 0, 0});
  place_on_platform(m, {.up = "z", .fit_m = 0.01, .fit_axis = 'z'});
  EXPECT_NEAR(bounds(m.V).size().z(), 0.01, 1e-15);
  EXPECT_NEAR(bounds(m.V).size().x(), 0.015, 1e-15);
}

TEST(Placement, YUpModelIsStoodOnItsBase) {
  // A model lying along +y (as Collada/glTF come from assimp): its y extent becomes height.
  Mesh m = offset_box(0.03, 0.05, 0.02, {0, 0.4, 0});
  const Placement p = place_on_platform(m, {.up = "y", .fit_m = std::nullopt});
  const Bounds b = bounds(m.V);
  EXPECT_NEAR(b.size().z(), 0.05, 1e-15);   // old y
  EXPECT_NEAR(b.size().y(), 0.02, 1e-15);   // old z
  EXPECT_NEAR(b.size().x(), 0.03, 1e-15);
  EXPECT_NEAR(p.rotation.determinant(), 1.0, 1e-15);
  // +y maps to +z exactly.
  EXPECT_TRUE((p.rotation * Eigen::Vector3d::UnitY()).isApprox(Eigen::Vector3d::UnitZ()));
}

TEST(Placement, EveryUpAxisMapsToPlusZ) {
  const std::pair<const char*, Eigen::Vector3d> cases[] = {
      {"z", Eigen::Vector3d::UnitZ()},   {"y", Eigen::Vector3d::UnitY()},   {"x", Eigen::Vector3d::UnitX()},
      {"-z", -Eigen::Vector3d::UnitZ()}, {"-y", -Eigen::Vector3d::UnitY()}, {"-x", -Eigen::Vector3d::UnitX()}};
  for (const auto& [name, axis] : cases) {
    const Eigen::Matrix3d r = up_axis_rotation(name);
    EXPECT_LT((r * axis - Eigen::Vector3d::UnitZ()).norm(), 1e-15) << name;
    EXPECT_NEAR(r.determinant(), 1.0, 1e-15) << name;
  }
  EXPECT_THROW(up_axis_rotation("w"), Error);
}

TEST(Placement, BadInputsAreErrors) {
  Mesh empty;
  EXPECT_THROW(place_on_platform(empty, {}), Error);
  Mesh m = make_pyramid_mold(0.1, 0.04);
  EXPECT_THROW(place_on_platform(m, {.up = "z", .fit_m = -1.0}), Error);
  m.V(0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(place_on_platform(m, {}), Error);
}

TEST(SheetFit, FitsInsideTheDefaultFormingArea) {
  // Default sheet 240 x 260 mm, 10 mm clamp overlap per side: 220 x 240 mm usable.
  Bounds b{{-0.1, -0.1, 0}, {0.1, 0.1, 0.05}};
  const SheetFit f = check_sheet_fit(b, Params{});
  EXPECT_TRUE(f.fits);
  EXPECT_NEAR(f.usable_x_m, 0.22, 1e-15);
  EXPECT_NEAR(f.usable_y_m, 0.24, 1e-15);
  EXPECT_TRUE(f.message.empty());
}

TEST(SheetFit, TooLargeSaysByHowMuchAndWhatFits) {
  // 300 x 120 mm: 80 mm too wide; the fitting largest extent is 300 * 220/300 = 220 mm.
  Bounds b{{-0.15, -0.06, 0}, {0.15, 0.06, 0.05}};
  const SheetFit f = check_sheet_fit(b, Params{});
  EXPECT_FALSE(f.fits);
  EXPECT_NEAR(f.over_x_m, 0.08, 1e-12);
  EXPECT_EQ(f.over_y_m, 0.0);
  EXPECT_NEAR(f.largest_fitting_horizontal_m, 0.22, 1e-12);
  EXPECT_NE(f.message.find("80 mm too wide"), std::string::npos) << f.message;
  EXPECT_NE(f.message.find("--fit-mm 220"), std::string::npos) << f.message;
  // Placing at the suggested size makes it fit.
  Mesh m = offset_box(0.3, 0.12, 0.05, {0, 0, 0});
  place_on_platform(m, {.up = "z", .fit_m = f.largest_fitting_horizontal_m});
  EXPECT_TRUE(check_sheet_fit(bounds(m.V), Params{}).fits);
}

TEST(SheetFit, TallerThanTheChamber) {
  Params p;
  p.chamber_depth_mm = 100;
  Bounds b{{-0.05, -0.05, 0}, {0.05, 0.05, 0.2}};
  const SheetFit f = check_sheet_fit(b, p);
  EXPECT_FALSE(f.fits);
  EXPECT_NEAR(f.over_z_m, 0.1, 1e-12);
  EXPECT_NEAR(f.largest_fitting_horizontal_m, 0.05, 1e-12);  // 100 mm * 100/200
  EXPECT_NE(f.message.find("100 mm too tall"), std::string::npos) << f.message;
}
