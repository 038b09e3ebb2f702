// Large displacements as a roughly aligned scan has them: 150 px and more, smooth but not a
// homography, with blur, noise, a lighting gradient and a colour cast. DIS alone misses them
// by pixels; the default method (matched features, sparse-to-dense, refinement) does not.
#include <gtest/gtest.h>

#include <cstdio>

#include "tf/vision/calibration_pattern.hpp"
#include "tf/vision/optical_flow.hpp"
#include "vision_test_images.hpp"

using namespace tf::vision;

TEST(FlowLarge, RoughlyAlignedScanAt2048) {
  const int n = 2048;
  const PatternOptions po = test_images::square_pattern_options(n, 21);
  const PatternLayout L = pattern_layout(po);
  const cv::Mat ref = test_images::rgb_mat(render_pattern(L, po));
  // 8 degrees of rotation (200 px at the corners), a 140 px shift and 45 px of waves.
  const auto warp = test_images::SmoothWarp::random(n, n, 45.0, 3, 8.0 * M_PI / 180, 120, -80, 21);
  cv::Mat img;
  FlowField truth;
  test_images::warp_by(ref, warp, img, truth);
  img = test_images::degrade(img, 1.2, 3.0, 5);
  auto mask = test_images::inside_mask(truth, 48);
  double biggest = 0;
  for (int i = 0; i < n * n; ++i)
    if (mask[i]) biggest = std::max(biggest, double(std::hypot(truth.uv[2 * i], truth.uv[2 * i + 1])));
  ASSERT_GT(biggest, 140.0);
  test_images::exclude_marks(mask, L, n);

  FlowReport rep;
  const FlowField f = compute_flow(test_images::image_of(ref), test_images::image_of(img), FlowOptions{}, &rep);
  const EndPointError e = end_point_error(f, truth, mask);
  std::printf("largest displacement %.0f px; %s: %d/%d consistent matches, %.2f s, EPE mean %.3f px, p95 %.3f px\n", biggest,
              flow_method_name(rep.method).c_str(), rep.consistent_matches, rep.matches, rep.seconds, e.mean, e.p95);
  EXPECT_LT(e.mean, 0.3);

  FlowOptions dis;
  dis.method = FlowMethod::kDis;
  const EndPointError d = end_point_error(compute_flow(test_images::image_of(ref), test_images::image_of(img), dis), truth, mask);
  std::printf("dis alone: EPE mean %.2f px\n", d.mean);
  EXPECT_GT(d.mean, 1.0);  // the test pair is beyond small-motion methods
}
