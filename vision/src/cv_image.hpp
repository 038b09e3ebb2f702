#pragma once
// Private to vision/: tf::sim::Image (RGB, no OpenCV in its header) to and from cv::Mat.
// OpenCV's own order is BGR; these helpers are the one place that swaps channels.
#include <opencv2/core.hpp>

#include "tf/sim/mesh/mesh.hpp"

namespace tf::vision::detail {

// A BGR CV_8UC3 copy of an RGB image.
cv::Mat to_bgr(const sim::Image& image);
// An RGB tf::sim::Image from a BGR CV_8UC3 (or grey CV_8UC1) matrix.
sim::Image from_bgr(const cv::Mat& bgr);

}  // namespace tf::vision::detail
