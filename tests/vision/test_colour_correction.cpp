// Colour correction: a pattern whose colours a camera shifted (cross-talk between channels,
// gains, offset, a gamma change) is brought back to the printed checker values.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "tf/vision/calibration_pattern.hpp"
#include "tf/vision/colour_correction.hpp"
#include "vision_test_images.hpp"

using namespace tf::vision;

namespace {

// A camera's colour response: linear cross-talk and gains on linear light, an offset, and a
// gamma different from sRGB's.
Eigen::Vector3d camera(const Eigen::Vector3d& srgb) {
  Eigen::Vector3d lin;
  for (int k = 0; k < 3; ++k) lin[k] = std::pow(srgb[k] / 255.0, 2.2);
  Eigen::Matrix3d M;
  M << 0.80, 0.15, 0.02,
       0.06, 0.85, 0.04,
       0.03, 0.20, 0.62;
  const Eigen::Vector3d o = M * lin;
  Eigen::Vector3d out;
  for (int k = 0; k < 3; ++k) out[k] = std::clamp(255.0 * std::pow(std::clamp(o[k], 0.0, 1.0), 1 / 2.0) + 3.0, 0.0, 255.0);
  return out;
}

}  // namespace

TEST(ColourCorrection, ShiftedCheckerComesBackToItsReference) {
  PatternOptions o;
  o.dpi = 100;
  const PatternLayout L = pattern_layout(o);
  tf::sim::Image im = render_pattern(L, o);
  for (size_t i = 0; i < im.rgb.size(); i += 3) {
    const Eigen::Vector3d c = camera({double(im.rgb[i]), double(im.rgb[i + 1]), double(im.rgb[i + 2])});
    for (int k = 0; k < 3; ++k) im.rgb[i + k] = static_cast<std::uint8_t>(std::lround(c[k]));
  }
  const auto seen = detect_colour_checker(im);
  ASSERT_TRUE(seen.has_value()) << "the checker of a colour-shifted pattern was not found";
  CheckerColours printed;
  for (int i = 0; i < 24; ++i) printed[i] = L.checker.patches[i].srgb;
  const double before = mean_delta_e76(seen->srgb, printed);
  const ColourCorrection cc(seen->srgb, printed);
  // Applied to the whole image, then the checker read again: what the flow would see.
  const auto again = detect_colour_checker(cc.apply(im));
  ASSERT_TRUE(again.has_value());
  const double after = mean_delta_e76(again->srgb, printed);
  double worst = 0;
  for (int i = 0; i < 24; ++i) worst = std::max(worst, delta_e76(again->srgb[i], printed[i]));
  std::printf("checker mean Delta E*ab (CIE76): %.2f shifted, %.2f corrected (worst patch %.2f)\n", before, after, worst);
  EXPECT_GT(before, 8.0);  // the shift is real
  EXPECT_LT(after, 3.0);
  EXPECT_LT(worst, 8.0);
}

TEST(ColourCorrection, NoCheckerNoReading) {
  // Noise only: a pattern with its checker covered by more noise.
  cv::Mat noise(600, 600, CV_8UC3);
  cv::RNG(3).fill(noise, cv::RNG::UNIFORM, 0, 255);
  EXPECT_FALSE(detect_colour_checker(test_images::image_of(noise)).has_value());
}

TEST(ColourCorrection, DeltaEOfKnownColours) {
  EXPECT_NEAR(delta_e76({255, 255, 255}, {0, 0, 0}), 100.0, 0.05);  // L* 100 against 0
  EXPECT_NEAR(delta_e76({10, 120, 200}, {10, 120, 200}), 0.0, 1e-9);
}
