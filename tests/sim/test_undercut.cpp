// The undercut report (find_undercuts) against analytic areas of polygonal solids, and its picture.
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "tf/sim/error.hpp"
#include "tf/sim/mesh/image_io.hpp"
#include "tf/sim/mold/mold.hpp"
#include "tf/sim/mold/example_molds.hpp"
#include "tf/sim/mold/mold_shapes.hpp"

using namespace tf::sim;

namespace {
constexpr double mm = 1e-3;
constexpr int kSegments = 32;

// Area of the regular n-gon with circumradius r, in mm² (r in metres).
double ngon_area_mm2(double r) { return 0.5 * kSegments * std::sin(2 * std::numbers::pi / kSegments) * r * r * 1e6; }
double ngon_side(double r) { return 2 * r * std::sin(std::numbers::pi / kSegments); }

// Mushroom: stem radius r1, height h, cap radius r2, thickness t.
Mesh mushroom(double r1, double h, double r2, double t) {
  return make_revolved({{0, 0}, {r1, 0}, {r1, h}, {r2, h}, {r2, h + t}, {0, h + t}}, kSegments);
}
}  // namespace

TEST(Undercuts, MushroomReportsItsCapUndersideAndShadowedStem) {
  const double r1 = 5 * mm, h = 20 * mm, r2 = 15 * mm, t = 4 * mm;
  const UndercutReport r = find_undercuts(mushroom(r1, h, r2, t));
  const double underside = ngon_area_mm2(r2) - ngon_area_mm2(r1);
  const double stem = kSegments * ngon_side(r1) * h * 1e6;
  EXPECT_NEAR(r.facing_down_area_mm2, underside, 1e-6 * underside);
  EXPECT_NEAR(r.occluded_area_mm2, stem, 1e-6 * stem);
  EXPECT_NEAR(r.undercut_area_mm2, underside + stem, 1e-6 * (underside + stem));
  // Faces: the underside annulus (2 per segment) and the stem wall (2 per segment).
  EXPECT_EQ(r.undercut_faces, 4 * kSegments);
  EXPECT_EQ(r.faces.size(), static_cast<size_t>(4 * kSegments));
  EXPECT_NEAR(r.base_area_mm2, ngon_area_mm2(r1), 1e-6);
  // The cap's rim is a vertical wall the sheet reaches: no draft, so it grips.
  EXPECT_NEAR(r.zero_draft_area_mm2, kSegments * ngon_side(r2) * t * 1e6, 1e-6);
}

TEST(Undercuts, PyramidHasNone) {
  const UndercutReport r = find_undercuts(make_pyramid_mold(30 * mm, 20 * mm));
  EXPECT_EQ(r.undercut_faces, 0);
  EXPECT_DOUBLE_EQ(r.undercut_area_mm2, 0.0);
  EXPECT_NEAR(r.base_area_mm2, 900.0, 1e-9);
  EXPECT_EQ(r.zero_draft_area_mm2, 0.0);
  const double slant = 4 * 0.5 * 30 * std::hypot(15.0, 20.0);
  EXPECT_NEAR(r.reachable_area_mm2, slant, 1e-9 * slant);
}

TEST(Undercuts, InvertedPyramidOnAStemIsAllUndercutBelowItsTop) {
  // A box floating under a larger box (two disjoint parts in one mesh): the lower box is fully
  // shadowed, the upper box's underside faces down.
  const Mesh m = concatenate({make_box({-2 * mm, -2 * mm, 0}, {2 * mm, 2 * mm, 5 * mm}),
                              make_box({-10 * mm, -10 * mm, 8 * mm}, {10 * mm, 10 * mm, 9 * mm})});
  const UndercutReport r = find_undercuts(m);
  EXPECT_NEAR(r.facing_down_area_mm2, 400.0, 1e-9);
  EXPECT_NEAR(r.occluded_area_mm2, 16.0 + 4 * 4 * 5, 1e-9);  // the small box's top and walls
  EXPECT_NEAR(r.base_area_mm2, 16.0, 1e-9);
}

TEST(Undercuts, PictureIsWrittenWithRedUndercuts) {
  const Mesh m = mushroom(5 * mm, 20 * mm, 15 * mm, 4 * mm);
  const UndercutReport r = find_undercuts(m);
  const auto path = std::filesystem::temp_directory_path() / "tf_test_undercut.png";
  write_undercut_png(m, r, path.string(), 400, 300);
  const Image img = load_image(path.string());
  EXPECT_EQ(img.width, 400);
  EXPECT_EQ(img.height, 300);
  // The right half looks from below: the red underside must show there.
  int red_right = 0, red_left = 0;
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) {
      const std::uint8_t* p = &img.rgb[(static_cast<size_t>(y) * img.width + x) * 3];
      if (p[0] > 120 && p[1] < 60 && p[2] < 60) ++(x < 200 ? red_left : red_right);
    }
  }
  EXPECT_GT(red_right, 2000);
  EXPECT_LT(red_left, red_right);
  std::filesystem::remove(path);
  UndercutReport wrong = r;
  wrong.face_class.pop_back();
  EXPECT_THROW(write_undercut_png(m, wrong, path.string()), Error);
}
