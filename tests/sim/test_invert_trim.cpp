// The trim line against sheets whose plate contact is known in closed form: the sheet lies on
// the plate (its mid-surface half a thickness above it) and rises smoothly into a part, z =
// c (R - r)^2 inside radius R, and near the sheet's border it climbs back towards the clamp
// frame. The level z = plate + h is then the circle r* = R - sqrt((h - t/2) / c): every point
// of the trim line, and every segment's midpoint, must lie on it within half a print pixel; the
// outer loop by the clamp frame is not a part's and must be left out; a ring-shaped part gives
// its outline and its hole.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "invert_test_support.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/print/trim_line.hpp"

using namespace tf::sim;

namespace {

constexpr double kPlate = 2.0, kHalfT = 0.5, kC = 0.02;  // plate z (mm), half thickness, curvature
constexpr double kHalfPixel300 = 0.5 * 25.4 / 300;

// The sheet climbing towards the clamp frame near its border (the vacuum box walls).
double rim(const Eigen::Vector2d& p) {
  return 2.0 * std::max(0.0, std::abs(p.x()) - 105) + 2.0 * std::max(0.0, std::abs(p.y()) - 115);
}

template <class Rise>
SheetCorrespondence sheet_with(Rise rise) {
  return sheet_grid(0.5, [&](const Eigen::Vector2d& p) {
    return Eigen::Vector3d(p.x(), p.y(), kPlate + kHalfT + rise(p.norm()) + rim(p));
  });
}

void expect_on_circle(const TrimLoop& l, double radius, double tol) {
  for (size_t i = 0; i < l.flat_mm.size(); ++i) {
    const Eigen::Vector2d a = l.flat_mm[i], b = l.flat_mm[(i + 1) % l.flat_mm.size()];
    EXPECT_NEAR(a.norm(), radius, tol) << "point " << i;
    EXPECT_NEAR((0.5 * (a + b)).norm(), radius, tol) << "segment " << i;
  }
}

}  // namespace

TEST(TrimLine, LiesOnThePlateContactWithinHalfAPixel) {
  constexpr double R = 40;
  const SheetCorrespondence s = sheet_with([&](double r) { return r < R ? kC * (R - r) * (R - r) : 0.0; });
  const double h = 2 * kHalfT;  // the sheet's thickness above the plate, prepare's default
  const TrimLine t = trim_line(s, kPlate * 1e-3, h * 1e-3);
  ASSERT_EQ(t.loops.size(), 1u);
  EXPECT_FALSE(t.loops[0].hole);
  EXPECT_GE(t.dropped_pieces, 1);  // the loop by the clamp frame
  const double r_star = R - std::sqrt((h - kHalfT) / kC);
  expect_on_circle(t.loops[0], r_star, kHalfPixel300);
  EXPECT_NEAR(t.flat_length_mm, 2 * M_PI * r_star, 0.01 * r_star);
  // On the formed sheet the loop is at the level.
  for (const Eigen::Vector3d& q : t.loops[0].formed_m) EXPECT_NEAR(q.z() * 1e3, kPlate + h, 1e-9);
  // A user-given height on the part.
  const TrimLine t5 = trim_line(s, kPlate * 1e-3, 5e-3);
  ASSERT_EQ(t5.loops.size(), 1u);
  expect_on_circle(t5.loops[0], R - std::sqrt((5 - kHalfT) / kC), kHalfPixel300);
}

TEST(TrimLine, RingPartGivesItsOutlineAndItsHole) {
  // Raised between r = 15 and 45: contours at 30 -+ (15 - sqrt((h - t/2) / c)).
  const SheetCorrespondence s = sheet_with([](double r) {
    const double d = std::max(0.0, 15 - std::abs(r - 30));
    return kC * d * d;
  });
  const TrimLine t = trim_line(s, kPlate * 1e-3, 1e-3);
  ASSERT_EQ(t.loops.size(), 2u);
  const double w = 15 - std::sqrt(0.5 / kC);
  for (const TrimLoop& l : t.loops) expect_on_circle(l, l.hole ? 30 - w : 30 + w, kHalfPixel300);
  EXPECT_NE(t.loops[0].hole, t.loops[1].hole);
}

TEST(TrimLine, SvgHasOnePathPerLoopInSheetMillimetres) {
  constexpr double R = 40;
  const SheetCorrespondence s = sheet_with([&](double r) { return r < R ? kC * (R - r) * (R - r) : 0.0; });
  const TrimLine t = trim_line(s, kPlate * 1e-3, 1e-3);
  const std::string path = (std::filesystem::temp_directory_path() / ("tf_trim_" + std::to_string(::getpid()) + ".svg")).string();
  write_trim_svg(t, kSheetW, kSheetL, path);
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string svg = ss.str();
  EXPECT_NE(svg.find("width=\"240.0000mm\" height=\"260.0000mm\" viewBox=\"0 0 240.0000 260.0000\""), std::string::npos);
  size_t paths = 0;
  for (size_t p = svg.find("<path"); p != std::string::npos; p = svg.find("<path", p + 1)) ++paths;
  EXPECT_EQ(paths, 1u);
  // The first point, in SVG coordinates (origin top-left, y down).
  const Eigen::Vector2d q = t.loops[0].flat_mm[0];
  std::ostringstream first;
  first.precision(4);
  first << std::fixed << "M" << q.x() + 120 << " " << 130 - q.y();
  EXPECT_NE(svg.find(first.str()), std::string::npos);
  std::filesystem::remove(path);
  EXPECT_THROW(write_trim_svg(t, kSheetW, kSheetL, "/nonexistent-dir/trim.svg"), Error);
  EXPECT_THROW(trim_line(s, 0, 0), Error);
}
