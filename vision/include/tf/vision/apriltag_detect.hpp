#pragma once
// AprilTag (tag36h11) detection in an RGB image, through the AprilTag 3 library. One small
// file meant to be shared by every part of vision/ that finds tags (the calibration scan's
// pattern, the sheet-to-mold registration).
//
// Corner order: as the library gives it, counter-clockwise in the tag's own frame starting
// at its (-1, +1) corner. For a tag drawn upright in an image (row 0 at the top) that is:
// corners[0] bottom-left, [1] bottom-right, [2] top-right, [3] top-left, in pixels with the
// centre of the top-left pixel at (0, 0) (OpenCV's convention, used throughout vision/). tag_corners_upright() gives the same order for
// a tag whose position is known, so detected and expected corners pair up index by index.
#include <Eigen/Core>
#include <array>
#include <vector>

#include "tf/sim/mesh/mesh.hpp"

namespace tf::vision {

struct DetectedTag {
  int id = 0;
  std::array<Eigen::Vector2d, 4> corners_px;  // see the order above
  Eigen::Vector2d center_px{0, 0};
  double decision_margin = 0;  // the library's confidence; larger is better
  int hamming = 0;             // bits corrected
};

struct TagDetectOptions {
  float quad_decimate = 1.0f;  // 1: full resolution (corners to a fraction of a pixel)
  float quad_sigma = 0.0f;     // Gaussian blur before quad detection (noisy images: 0.8)
  int max_hamming = 1;         // accept detections with at most this many corrected bits
  double min_decision_margin = 20.0;
  int threads = 2;
};

// All tag36h11 tags found in the image, sorted by id; a tag id seen twice keeps the detection
// with the larger decision margin.
std::vector<DetectedTag> detect_apriltags(const sim::Image& image, const TagDetectOptions& options = {});

// The four corners (the black square's, in the detection order above) of an upright tag whose
// black square is centred at center_px with edge edge_px, in an image with row 0 at the top.
std::array<Eigen::Vector2d, 4> tag_corners_upright(const Eigen::Vector2d& center_px, double edge_px);

}  // namespace tf::vision
