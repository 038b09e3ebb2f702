#pragma once
// Camera intrinsics from images of an AprilTag grid board (tag_sheets.hpp's
// layout_calibration_board, or any layout file of the registration schema with z_mm = 0):
// every detected tag gives four corners at known board positions; OpenCV's calibrateCamera
// fits the pinhole matrix and the k1, k2, p1, p2, k3 distortion. A calibration is refused
// when it cannot be trusted: too few usable views, a reprojection error too high, or the
// board seen from one angle only (the focal length and the distortion are then confounded
// with the board's distance).
#include <string>
#include <vector>

#include "tf/vision/registration.hpp"

namespace tf::vision {

struct CalibrationOptions {
  int min_views = 6;               // usable views needed
  int min_tags_per_view = 6;       // a view with fewer detected board tags is not used
  double max_rms_px = 1.0;         // overall reprojection error (rms, px) above which the result is refused
  double min_angle_spread_deg = 15;  // the board normals of the views must differ by at least this much
  DetectionOptions detection;
};

struct CalibrationView {
  std::string name;
  int tags = 0;
  bool used = false;
  std::string why_not;             // when not used
  double rms_px = 0;               // this view's reprojection error
  double tilt_deg = 0;             // the board's normal against the optical axis
};

struct CalibrationResult {
  bool ok = false;
  std::string error;               // why the calibration was refused
  CameraModel camera;              // filled when the fit ran (even when refused, for inspection)
  double rms_px = 0;
  double angle_spread_deg = 0;     // largest angle between two views' board normals
  std::vector<CalibrationView> views;
  std::vector<std::string> warnings;
};

// images[i] is named names[i] in messages. All images must be the same size (throws otherwise).
CalibrationResult calibrate_camera(const std::vector<sim::Image>& images, const std::vector<std::string>& names,
                                   const TagLayout& board, const CalibrationOptions& options = {});

}  // namespace tf::vision
