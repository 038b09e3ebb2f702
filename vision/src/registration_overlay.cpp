// registration.hpp draw_registration_overlay: what the operator looks at. Detected tags
// outlined, the sheet tags' expected places (zero offset) marked, the correction in words.
#include <Eigen/Dense>
#include <cmath>
#include <cstring>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "tf/vision/registration.hpp"

namespace tf::vision {

namespace {

const cv::Scalar kFrame(60, 140, 255), kSheet(40, 220, 40), kDropped(255, 40, 40), kExpected(255, 230, 0), kText(255, 255, 255);

std::string fixed(double v, int digits) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%+.*f", digits, v);
  return buf;
}

}  // namespace

sim::Image draw_registration_overlay(const sim::Image& rgb, const CameraModel& camera, const TagLayout& sheet,
                                     const RegistrationResult& r) {
  cv::Mat img(rgb.height, rgb.width, CV_8UC3);
  std::memcpy(img.data, rgb.rgb.data(), rgb.rgb.size());
  const int thick = std::max(1, rgb.width / 640);
  std::set<int> dropped;
  for (const auto& t : r.residuals)
    if (!t.used) dropped.insert(t.id);
  std::set<int> frame_used(r.frame_tags_used.begin(), r.frame_tags_used.end());
  for (const auto& d : r.detections) {
    std::vector<cv::Point> poly;
    for (const auto& c : d.corners_px) poly.emplace_back(static_cast<int>(std::lround(c.x())), static_cast<int>(std::lround(c.y())));
    const cv::Scalar col = dropped.count(d.id) ? kDropped : frame_used.count(d.id) ? kFrame : sheet.find(d.id) ? kSheet : kDropped;
    cv::polylines(img, poly, true, col, thick, cv::LINE_AA);
    cv::putText(img, std::to_string(d.id), poly[3] + cv::Point(0, -4 * thick), cv::FONT_HERSHEY_SIMPLEX, 0.4 * thick, col, thick, cv::LINE_AA);
  }
  if (r.pose_ok) {
    // Where each sheet tag's centre would be with the sheet in place, joined to where it is
    // (the join drawn 10 times longer, so a millimetre shows).
    cv::Mat K, D, R, rvec, tvec;
    cv::eigen2cv(camera.camera_matrix, K);
    D = (cv::Mat_<double>(1, 5) << camera.distortion[0], camera.distortion[1], camera.distortion[2], camera.distortion[3], camera.distortion[4]);
    cv::eigen2cv(r.R_camera, R);
    cv::Rodrigues(R, rvec);
    cv::eigen2cv(r.t_camera, tvec);
    std::vector<cv::Point3d> expected;
    for (const auto& t : sheet.tags) expected.emplace_back(t.center_mm.x(), t.center_mm.y(), 0.0);
    std::vector<cv::Point2d> px;
    cv::projectPoints(expected, rvec, tvec, K, D, px);
    for (size_t i = 0; i < px.size(); ++i) {
      const cv::Point p(static_cast<int>(std::lround(px[i].x)), static_cast<int>(std::lround(px[i].y)));
      cv::drawMarker(img, p, kExpected, cv::MARKER_CROSS, 12 * thick, thick, cv::LINE_AA);
      for (const auto& d : r.detections)
        if (d.id == sheet.tags[i].id) {
          const cv::Point2d at(d.center_px.x(), d.center_px.y());
          const cv::Point2d tip = at + 10.0 * (px[i] - at);
          cv::arrowedLine(img, at, tip, kExpected, thick, cv::LINE_AA, 0, 0.2);
        }
    }
  }
  // The banner: the correction, then the numbers.
  const double scale = rgb.width / 1400.0;
  const int banner = static_cast<int>(std::lround(80 * scale));
  cv::Mat top = img(cv::Rect(0, 0, img.cols, std::min(img.rows, banner)));
  top *= 0.35;
  const std::string line1 = r.ok ? r.correction_text() : "NOT REGISTERED: " + r.error;
  std::string line2;
  if (r.ok)
    line2 = "dx " + fixed(r.dx_mm, 2) + " mm  dy " + fixed(r.dy_mm, 2) + " mm  rotation " + fixed(r.rotation_deg, 3) +
            " deg  (+/- " + fixed(std::hypot(r.sigma_dx_mm, r.sigma_dy_mm), 3).substr(1) + " mm)   tags: " +
            std::to_string(r.sheet_tags_used.size()) + " sheet, " + std::to_string(r.frame_tags_used.size()) + " frame";
  if (!r.sheet_tags_missing.empty() || !r.frame_tags_missing.empty()) {
    line2 += "   missing:";
    for (int id : r.sheet_tags_missing) line2.append(" ").append(std::to_string(id));
    for (int id : r.frame_tags_missing) line2.append(" ").append(std::to_string(id));
  }
  cv::putText(img, line1, cv::Point(static_cast<int>(12 * scale), static_cast<int>(34 * scale)), cv::FONT_HERSHEY_SIMPLEX,
              0.9 * scale, r.ok ? kText : kDropped, std::max(1, static_cast<int>(2 * scale)), cv::LINE_AA);
  cv::putText(img, line2, cv::Point(static_cast<int>(12 * scale), static_cast<int>(66 * scale)), cv::FONT_HERSHEY_SIMPLEX,
              0.6 * scale, kText, std::max(1, static_cast<int>(1.5 * scale)), cv::LINE_AA);
  sim::Image out;
  out.width = rgb.width;
  out.height = rgb.height;
  out.rgb.assign(img.data, img.data + rgb.rgb.size());
  return out;
}

}  // namespace tf::vision
