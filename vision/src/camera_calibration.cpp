// camera_calibration.hpp: AprilTag board corners -> cv::calibrateCamera, with the checks that
// make a calibration refuse rather than mislead.
#include "tf/vision/camera_calibration.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "tf/sim/error.hpp"

namespace tf::vision {

CalibrationResult calibrate_camera(const std::vector<sim::Image>& images, const std::vector<std::string>& names,
                                   const TagLayout& board, const CalibrationOptions& o) {
  if (images.empty()) throw sim::Error("camera-calibrate: no images given");
  for (const auto& t : board.tags)
    if (t.z_mm != 0) throw sim::Error(board.source + ": tag " + std::to_string(t.id) + " has z_mm " + std::to_string(t.z_mm) + "; a board is flat (z_mm 0)");
  const int W = images[0].width, H = images[0].height;
  for (size_t i = 0; i < images.size(); ++i)
    if (images[i].width != W || images[i].height != H)
      throw sim::Error(names[i] + " is " + std::to_string(images[i].width) + " x " + std::to_string(images[i].height) + ", " +
                       names[0] + " is " + std::to_string(W) + " x " + std::to_string(H) +
                       ": calibrate one resolution at a time");
  CalibrationResult r;
  TagDetector detector(o.detection);
  std::vector<std::vector<cv::Point3f>> obj;
  std::vector<std::vector<cv::Point2f>> img;
  std::vector<size_t> view_of;
  for (size_t i = 0; i < images.size(); ++i) {
    CalibrationView v;
    v.name = names[i];
    std::vector<cv::Point3f> ob;
    std::vector<cv::Point2f> im;
    for (const auto& d : detector.detect(images[i])) {
      const RegistrationTag* t = board.find(d.id);
      if (!t) continue;
      const auto c = tag_corners_mm(*t);
      for (int k = 0; k < 4; ++k) {
        ob.emplace_back(static_cast<float>(c[k].x()), static_cast<float>(c[k].y()), 0.f);
        im.emplace_back(static_cast<float>(d.corners_px[k].x()), static_cast<float>(d.corners_px[k].y()));
      }
      ++v.tags;
    }
    if (v.tags < o.min_tags_per_view) {
      v.why_not = std::to_string(v.tags) + " board tags found, " + std::to_string(o.min_tags_per_view) + " needed";
    } else {
      v.used = true;
      obj.push_back(std::move(ob));
      img.push_back(std::move(im));
      view_of.push_back(r.views.size());
    }
    r.views.push_back(v);
  }
  for (const auto& v : r.views)
    if (!v.used) r.warnings.push_back(v.name + " not used: " + v.why_not);
  const int used = static_cast<int>(obj.size());
  if (used < std::max(3, o.min_views)) {
    r.error = "only " + std::to_string(used) + " usable views of the board (need " + std::to_string(std::max(3, o.min_views)) +
              "): take more pictures, the whole board sharp in each, tilted different ways";
    return r;
  }
  cv::Mat K, D;
  std::vector<cv::Mat> rvecs, tvecs;
  r.rms_px = cv::calibrateCamera(obj, img, cv::Size(W, H), K, D, rvecs, tvecs, 0,
                                 cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
  cv::cv2eigen(K, r.camera.camera_matrix);
  for (int i = 0; i < 5; ++i) r.camera.distortion[i] = D.at<double>(i);
  r.camera.width = W;
  r.camera.height = H;
  r.camera.reprojection_error_px = r.rms_px;
  r.camera.views = used;
  // Per view: its error and the board's normal in the camera.
  std::vector<Eigen::Vector3d> normals;
  for (int i = 0; i < used; ++i) {
    std::vector<cv::Point2f> proj;
    cv::projectPoints(obj[i], rvecs[i], tvecs[i], K, D, proj);
    double ss = 0;
    for (size_t k = 0; k < proj.size(); ++k) ss += std::pow(proj[k].x - img[i][k].x, 2) + std::pow(proj[k].y - img[i][k].y, 2);
    auto& v = r.views[view_of[i]];
    v.rms_px = std::sqrt(ss / proj.size());
    cv::Mat Rm;
    cv::Rodrigues(rvecs[i], Rm);
    const Eigen::Vector3d n(Rm.at<double>(0, 2), Rm.at<double>(1, 2), Rm.at<double>(2, 2));
    v.tilt_deg = std::acos(std::min(1.0, std::abs(n.z()))) * 180 / std::numbers::pi;
    normals.push_back(n);
  }
  for (size_t a = 0; a < normals.size(); ++a)
    for (size_t b = a + 1; b < normals.size(); ++b)
      r.angle_spread_deg = std::max(r.angle_spread_deg, std::acos(std::clamp(normals[a].dot(normals[b]), -1.0, 1.0)) * 180 / std::numbers::pi);
  if (r.rms_px > o.max_rms_px) {
    r.error = "reprojection error " + std::to_string(r.rms_px) + " px is above " + std::to_string(o.max_rms_px) +
              " px: blurred images, a board that is not flat, or a board file that does not match the print";
    return r;
  }
  if (r.angle_spread_deg < o.min_angle_spread_deg) {
    r.error = "the board is seen from one angle only (views within " + std::to_string(r.angle_spread_deg) +
              " deg of each other, need " + std::to_string(o.min_angle_spread_deg) +
              "): tilt it by 20-40 degrees towards each side and take more pictures";
    return r;
  }
  r.ok = true;
  return r;
}

}  // namespace tf::vision
