// The stretch map and its compensation. The map against a closed-form deformation: the sheet
// is pushed up into a smooth bump (a Gaussian), so the formed area is an integral the test
// computes itself, by fine quadrature of |dX/dx x dX/dy| over the flat sheet; the map summed
// over the print's pixels (ratio x pixel area) must give it, and give the mesh's own formed
// area. The compensation against the Beer-Lambert formula computed here, and its bounds.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "invert_test_support.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/print/stretch.hpp"

using namespace tf::sim;

namespace {

constexpr double kA = 25, kS = 30;  // bump height and width (mm)
Eigen::Vector3d bump(const Eigen::Vector2d& p) {
  return {p.x(), p.y(), kA * std::exp(-(p.x() * p.x() + p.y() * p.y()) / (kS * kS))};
}

// The formed area of the bump over the whole sheet, by midpoint quadrature with analytic
// derivatives: the area element is sqrt(1 + zx^2 + zy^2).
double bump_area_mm2() {
  const int n = 2400;
  double a = 0;
  const double hx = kSheetW / n, hy = kSheetL / n;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double x = -kSheetW / 2 + (i + 0.5) * hx, y = -kSheetL / 2 + (j + 0.5) * hy;
      const double z = kA * std::exp(-(x * x + y * y) / (kS * kS));
      const double zx = -2 * x / (kS * kS) * z, zy = -2 * y / (kS * kS) * z;
      a += std::sqrt(1 + zx * zx + zy * zy) * hx * hy;
    }
  return a;
}

double mesh_formed_area_mm2(const SheetCorrespondence& s) {
  double a = 0;
  for (Eigen::Index f = 0; f < s.F.rows(); ++f) {
    const Eigen::Vector3d A = s.formed_m.row(s.F(f, 0)), B = s.formed_m.row(s.F(f, 1)), C = s.formed_m.row(s.F(f, 2));
    a += 0.5 * (B - A).cross(C - A).norm() * 1e6;
  }
  return a;
}

}  // namespace

TEST(StretchMap, IntegratesToTheFormedArea) {
  const SheetCorrespondence sheet = sheet_grid(1.0, bump);
  const PrintGeometry g = PrintGeometry::for_sheet(kSheetW, kSheetL, 100);
  const StretchMap m = stretch_map(sheet, g);
  double integral = 0;
  long empty = 0;
  for (float r : m.ratio) {
    integral += r * g.pixel_mm() * g.pixel_mm();
    empty += r == 0;
  }
  // The print grid is whole pixels: it overhangs the sheet by at most half a pixel each side.
  const double overhang = g.width_px * g.pixel_mm() * g.height_px * g.pixel_mm() - kSheetW * kSheetL;
  EXPECT_LE(empty * g.pixel_mm() * g.pixel_mm(), std::abs(overhang) + 1.0);
  const double formula = bump_area_mm2(), mesh = mesh_formed_area_mm2(sheet);
  EXPECT_GT(formula, kSheetW * kSheetL * 1.01);  // the bump does stretch the sheet
  EXPECT_NEAR(integral, mesh, 1e-3 * mesh);
  EXPECT_NEAR(integral, formula, 2e-3 * formula);
  // At the bump's flank the ratio is the local area element: at (x, 0) with x = kS/sqrt(2)
  // (the steepest point) it is sqrt(1 + zx^2).
  const double x = kS / std::sqrt(2.0), z = kA * std::exp(-0.5), zx = 2 * x / (kS * kS) * z;
  const Eigen::Vector2d px = g.pixel_of_mm({x, 0.3});
  const float r = m.ratio[static_cast<size_t>(px.y()) * g.width_px + static_cast<size_t>(px.x())];
  EXPECT_NEAR(r, std::sqrt(1 + zx * zx), 0.02);
  EXPECT_NEAR(m.max_ratio, std::sqrt(1 + zx * zx), 0.02);
  // The picture has the map and a legend to its right.
  const Image pic = render_stretch_map(m, 400);
  EXPECT_GT(pic.width, 400);
  EXPECT_GT(pic.height, 400);
}

TEST(StretchCompensation, FollowsBeerLambertAndItsBounds) {
  const StretchCompensationOptions o;  // max ratio 3, d_max 1.6
  auto linear = [](double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); };
  // Mid grey (sRGB 128/255) on a sheet stretched to twice its area: density doubles.
  const double v = 128 / 255.0;
  const double out = compensated_channel(v, 2.0, o);
  EXPECT_NEAR(-std::log10(linear(out)), 2 * -std::log10(linear(v)), 1e-9);
  EXPECT_NEAR(out * 255, 61.0, 0.5);  // 128 -> 61: what docs/print-image.md states for this case
  // White has no toner and stays white; no stretch changes nothing; a ratio below 1 does not
  // lighten.
  EXPECT_EQ(compensated_channel(1.0, 2.5, o), 1.0);
  EXPECT_EQ(compensated_channel(v, 1.0, o), v);
  EXPECT_EQ(compensated_channel(v, 0.8, o), v);
  // Ratios above max_ratio are compensated as max_ratio.
  EXPECT_DOUBLE_EQ(compensated_channel(0.8, 10.0, o), compensated_channel(0.8, 3.0, o));
  // Saturated: a channel already at or beyond d_max is left alone; one that would need more
  // stops at d_max and says so.
  bool sat = false;
  EXPECT_EQ(compensated_channel(0.0, 2.0, o, &sat), 0.0);
  EXPECT_FALSE(sat);
  const double dark = 0.2;  // density 1.48: doubled it would be 2.96 > 1.6
  const double d = compensated_channel(dark, 2.0, o, &sat);
  EXPECT_TRUE(sat);
  EXPECT_NEAR(-std::log10(linear(d)), o.d_max, 1e-9);

  // On an image: only printed pixels with ratio > 1 change, each by the formula.
  const PrintGeometry g = PrintGeometry::for_sheet(10 * 25.4 / 100, 4 * 25.4 / 100, 100);  // 10 x 4 px
  StretchMap m;
  m.geometry = g;
  m.ratio.assign(40, 2.0f);
  m.ratio[1] = 1.0f;
  Image im;
  im.width = 10;
  im.height = 4;
  im.rgb.assign(120, 128);
  std::vector<std::uint8_t> printed(40, 1);
  printed[2] = 0;  // a clear window or background
  const StretchCompensationReport rep = compensate_stretch(im, printed, m, o);
  EXPECT_EQ(rep.pixels_changed, 38);
  EXPECT_EQ(im.rgb[0], std::lround(out * 255));
  EXPECT_EQ(im.rgb[3], 128);
  EXPECT_EQ(im.rgb[6], 128);
  EXPECT_NEAR(rep.largest_change, (128 - std::lround(out * 255)) / 255.0, 1e-6);
  std::vector<std::uint8_t> wrong(39, 1);
  EXPECT_THROW(compensate_stretch(im, wrong, m, o), Error);
}
