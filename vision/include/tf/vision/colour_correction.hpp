#pragma once
// Colour correction from the pattern's colour checker (paper §3.3: "color correction of the
// captured images to compensate for imperfections in the camera hardware and capture
// setup"): OpenCV's mcc module finds the 24-patch chart and reads its patches; its ccm module
// fits a colour correction matrix from what the camera saw to what was printed.
#include <Eigen/Core>
#include <array>
#include <memory>
#include <optional>
#include <vector>

#include "tf/sim/mesh/mesh.hpp"

namespace tf::vision {

using CheckerColours = std::array<Eigen::Vector3d, 24>;  // sRGB 0..255, patch order as colour_checker_reference()

struct CheckerReading {
  CheckerColours srgb;                   // mean colour of each patch as seen
  std::array<Eigen::Vector2d, 4> box_px; // the chart's corners in the image (OpenCV pixels)
};

// Pixel rectangle [x0, x1) x [y0, y1) to search; empty = the whole image.
struct PixelRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool empty() const { return x1 <= x0 || y1 <= y0; }
};

// The best MCC24 chart in the image (within `where`), or nothing.
std::optional<CheckerReading> detect_colour_checker(const sim::Image& image, const PixelRect& where = {});

// A fitted correction (3x3 matrix on linearised sRGB, gamma 2.2, CIEDE2000 loss).
class ColourCorrection {
 public:
  // Throws tf::sim::Error when the fit fails (degenerate patch colours).
  ColourCorrection(const CheckerColours& seen, const CheckerColours& printed);
  Eigen::Vector3d apply(const Eigen::Vector3d& srgb) const;
  sim::Image apply(const sim::Image& image) const;
  double loss() const;  // the fit's residual as ccm reports it

 private:
  struct Model;
  std::shared_ptr<const Model> model_;
};

// CIE 1976 colour difference Delta E*ab between two sRGB colours (0..255), via CIELAB (D65).
double delta_e76(const Eigen::Vector3d& srgb_a, const Eigen::Vector3d& srgb_b);
// Mean Delta E*ab over the 24 patches.
double mean_delta_e76(const CheckerColours& a, const CheckerColours& b);

}  // namespace tf::vision
