#pragma once
// Private to vision/: a textured mesh's texture rendered in its flat (ARAP) domain, with the
// face under every pixel so that flat positions map back to the surface.
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "tf/sim/mesh/mesh.hpp"

namespace tf::vision::detail {

// Flat coordinates (the flattening's units) to OpenCV pixels: col = (x - x0) / pixel,
// row = (y1 - y) / pixel (y up in the plane, rows down).
struct FlatFrame {
  double x0 = 0, y1 = 0, pixel = 1;
  int width = 0, height = 0;
  Eigen::Vector2d to_px(const Eigen::Vector2d& xy) const { return {(xy.x() - x0) / pixel, (y1 - xy.y()) / pixel}; }
};

// A frame around the flat coordinates with `pixel` per pixel and a border of `margin_px`.
FlatFrame flat_frame(const Eigen::Matrix<double, Eigen::Dynamic, 2>& flat, double pixel, int margin_px);

struct FlatRender {
  cv::Mat bgr;      // CV_8UC3, background grey 128
  cv::Mat face;     // CV_32S, face index under each pixel centre, -1 outside
  int untextured_faces = 0;
};

FlatRender render_flat(const sim::Mesh& mesh, const Eigen::Matrix<double, Eigen::Dynamic, 2>& flat, const FlatFrame& frame);

// The surface point (mesh units) at flat pixel p, or false when p is off the surface.
bool surface_point(const sim::Mesh& mesh, const Eigen::Matrix<double, Eigen::Dynamic, 2>& flat, const FlatFrame& frame,
                   const cv::Mat& face, const Eigen::Vector2d& p, Eigen::Vector3d& out);

}  // namespace tf::vision::detail
