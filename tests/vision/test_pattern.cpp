// The calibration pattern: tags where pattern.json says (detected by the AprilTag library),
// a checker that OpenCV's mcc module finds with the printed colours, noise in every channel
// at several scales, and pattern.json read back equal.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "tf/sim/error.hpp"
#include "tf/vision/apriltag_detect.hpp"
#include "tf/vision/calibration_pattern.hpp"
#include "tf/vision/colour_correction.hpp"
#include "vision_test_images.hpp"

using namespace tf::vision;

namespace {

struct Made {
  PatternOptions options;
  PatternLayout layout;
  tf::sim::Image image;
};

const Made& pattern_100dpi() {
  static const Made m = [] {
    Made x;
    x.options.dpi = 100;
    x.layout = pattern_layout(x.options);
    x.image = render_pattern(x.layout, x.options);
    return x;
  }();
  return m;
}

}  // namespace

TEST(Pattern, SizeFollowsSheetAndDpi) {
  const Made& m = pattern_100dpi();
  EXPECT_EQ(m.image.width, static_cast<int>(std::lround(240.0 / 25.4 * 100)));
  EXPECT_EQ(m.image.height, static_cast<int>(std::lround(260.0 / 25.4 * 100)));
  ASSERT_EQ(m.layout.tags.size(), 4u);
  ASSERT_EQ(m.layout.checker.patches.size(), 24u);
  // The marks stay outside the clamp and outside the forming area.
  for (const auto& t : m.layout.tags) {
    EXPECT_GT(std::abs(t.center_mm.x()), m.layout.forming_area.x1);
    EXPECT_LT(std::abs(t.center_mm.x()) + 0.625 * t.size_mm, 120.0 - 10.0);
  }
  EXPECT_LT(m.layout.checker.center_mm.y() + 0.5 * m.layout.checker.board_height_mm, m.layout.forming_area.y0);
}

TEST(Pattern, TagsDetectedAtTheirCornersInTheLibrarysOrder) {
  const Made& m = pattern_100dpi();
  const auto found = detect_apriltags(m.image);
  ASSERT_EQ(found.size(), 4u);
  // Drawn by pixel centres, the square's edges fall on pixel boundaries, up to half a pixel
  // from the ideal corners; the mean signed error shows a convention offset.
  Eigen::Vector2d mean(0, 0);
  for (const DetectedTag& d : found) {
    const RegistrationTag& t = m.layout.tags.at(d.id);
    const Eigen::Vector2d c = m.layout.geometry.pixel_of_mm(t.center_mm) - Eigen::Vector2d(0.5, 0.5);
    const auto expect = tag_corners_upright(c, t.size_mm / m.layout.geometry.pixel_mm());
    for (int k = 0; k < 4; ++k) {
      EXPECT_LT((d.corners_px[k] - expect[k]).norm(), 0.75) << "tag " << d.id << " corner " << k << " at "
                                                           << d.corners_px[k].transpose() << ", expected " << expect[k].transpose();
      mean += (d.corners_px[k] - expect[k]) / 16.0;
    }
  }
  EXPECT_LT(std::abs(mean.x()), 0.2);
  EXPECT_LT(std::abs(mean.y()), 0.2);
}

TEST(Pattern, CheckerFoundWithThePrintedColours) {
  const Made& m = pattern_100dpi();
  const auto seen = detect_colour_checker(m.image);
  ASSERT_TRUE(seen.has_value());
  CheckerColours printed;
  for (int i = 0; i < 24; ++i) printed[i] = m.layout.checker.patches[i].srgb;
  // Same order as printed, and close: the detector averages patch interiors.
  for (int i = 0; i < 24; ++i) EXPECT_LT(delta_e76(seen->srgb[i], printed[i]), 2.0) << "patch " << i;
}

TEST(Pattern, NoiseInEachChannelAtSeveralScalesAndDecorrelated) {
  const Made& m = pattern_100dpi();
  cv::Mat rgb = test_images::rgb_mat(m.image), f;
  // A noise-only window (the sheet's centre, far from the marks).
  const int n = 300;
  cv::Mat win = rgb(cv::Rect(rgb.cols / 2 - n / 2, rgb.rows / 2 - n / 2, n, n));
  win.convertTo(f, CV_32FC3);
  std::vector<cv::Mat> ch;
  cv::split(f, ch);
  for (int k = 0; k < 3; ++k) {
    cv::Mat fine = ch[k] - [&] { cv::Mat b; cv::GaussianBlur(ch[k], b, cv::Size(), 2.0); return b; }();
    cv::Mat coarse;
    cv::GaussianBlur(ch[k], coarse, cv::Size(), 8.0);
    cv::Scalar mf, sf, mc, sc;
    cv::meanStdDev(fine, mf, sf);
    cv::meanStdDev(coarse, mc, sc);
    EXPECT_GT(sf[0], 8.0) << "channel " << k << " lacks fine detail";
    EXPECT_GT(sc[0], 8.0) << "channel " << k << " lacks coarse detail";
  }
  for (int a = 0; a < 3; ++a)
    for (int b = a + 1; b < 3; ++b) {
      cv::Scalar ma, sa, mb, sb;
      cv::meanStdDev(ch[a], ma, sa);
      cv::meanStdDev(ch[b], mb, sb);
      const double cov = cv::mean((ch[a] - ma[0]).mul(ch[b] - mb[0]))[0];
      EXPECT_LT(std::abs(cov / (sa[0] * sb[0])), 0.15) << "channels " << a << ", " << b;
    }
}

TEST(Pattern, SeedChangesTheNoiseAndOnlyIt) {
  PatternOptions o = pattern_100dpi().options;
  o.seed = 99;
  const auto im = render_pattern(pattern_layout(o), o);
  size_t differ = 0;
  for (size_t i = 0; i < im.rgb.size(); ++i) differ += im.rgb[i] != pattern_100dpi().image.rgb[i];
  EXPECT_GT(differ, im.rgb.size() / 2);
  EXPECT_EQ(detect_apriltags(im).size(), 4u);
}

TEST(Pattern, JsonRoundTrip) {
  const PatternLayout& L = pattern_100dpi().layout;
  const PatternLayout back = parse_pattern_json(pattern_json(L), "pattern.json");
  EXPECT_EQ(back.geometry.width_px, L.geometry.width_px);
  EXPECT_EQ(back.geometry.height_px, L.geometry.height_px);
  ASSERT_EQ(back.tags.size(), L.tags.size());
  for (size_t i = 0; i < L.tags.size(); ++i) {
    EXPECT_EQ(back.tags[i].id, L.tags[i].id);
    EXPECT_EQ(back.tags[i].center_mm, L.tags[i].center_mm);
  }
  for (int i = 0; i < 24; ++i) {
    EXPECT_EQ(back.checker.patches[i].center_mm, L.checker.patches[i].center_mm);
    EXPECT_EQ(back.checker.patches[i].srgb, L.checker.patches[i].srgb);
  }
  EXPECT_EQ(back.forming_area.x0, L.forming_area.x0);
}

TEST(Pattern, BadInputNamesTheProblem) {
  PatternOptions o;
  o.sheet_width_mm = 80;
  o.sheet_length_mm = 80;
  try {
    pattern_layout(o);
    FAIL() << "a sheet too small for the marks was accepted";
  } catch (const tf::sim::Error& e) {
    EXPECT_NE(std::string(e.what()).find("no room"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_pattern_json("{\"kind\": \"something else\"}", "p.json"), tf::sim::Error);
  EXPECT_THROW(parse_pattern_json("not json", "p.json"), tf::sim::Error);
}
