// registration.hpp: from detected tags to the sheet's offset on the platform.
//  1. the camera's pose from the frame tags' corners at their surveyed 3D positions (x, y, z_mm)
//     (SQPnP, then Levenberg-Marquardt on the reprojection error);
//  2. each sheet tag corner's ray (undistorted) met with the sheet plane z = 0;
//  3. the rigid motion (2D Kabsch) taking the corners' sheet positions to those points, with
//     tags that do not fit dropped and named;
//  4. the uncertainty: the fit's own (its residuals) plus the pose's (its reprojection
//     covariance carried through steps 2-3 by finite differences).
#include <Eigen/Dense>
#include <chrono>
#include <cmath>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <set>
#include <sstream>

#include "tf/sim/error.hpp"
#include "tf/vision/registration.hpp"

namespace tf::vision {

namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

std::string id_list(const std::vector<int>& ids) {
  std::string s;
  for (size_t i = 0; i < ids.size(); ++i) s += (i ? ", " : "") + std::to_string(ids[i]);
  return s;
}

struct Pose {
  cv::Mat rvec, tvec;  // x_camera = R x_platform + t
};

struct Rigid {
  double theta = 0;
  Eigen::Vector2d d{0, 0};
  Eigen::Vector2d apply(const Eigen::Vector2d& p) const {
    const double c = std::cos(theta), s = std::sin(theta);
    return {c * p.x() - s * p.y() + d.x(), s * p.x() + c * p.y() + d.y()};
  }
};

// Least-squares rotation + translation taking p[i] to q[i] (2D Kabsch).
Rigid fit_rigid(const std::vector<Eigen::Vector2d>& p, const std::vector<Eigen::Vector2d>& q) {
  Eigen::Vector2d pm = Eigen::Vector2d::Zero(), qm = Eigen::Vector2d::Zero();
  for (size_t i = 0; i < p.size(); ++i) pm += p[i], qm += q[i];
  pm /= static_cast<double>(p.size());
  qm /= static_cast<double>(p.size());
  double sc = 0, ss = 0;  // sum of cos and sin parts of the cross-covariance
  for (size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector2d a = p[i] - pm, b = q[i] - qm;
    sc += a.dot(b);
    ss += a.x() * b.y() - a.y() * b.x();
  }
  Rigid r;
  r.theta = std::atan2(ss, sc);
  r.d = qm - Rigid{r.theta, {0, 0}}.apply(pm);
  return r;
}

// Rays of image points (distorted pixels) met with the plane z = 0 of the platform.
std::vector<Eigen::Vector2d> on_sheet_plane(const std::vector<cv::Point2d>& px, const CameraModel& cam, const Pose& pose) {
  cv::Mat K, D;
  cv::eigen2cv(cam.camera_matrix, K);
  D = (cv::Mat_<double>(1, 5) << cam.distortion[0], cam.distortion[1], cam.distortion[2], cam.distortion[3], cam.distortion[4]);
  std::vector<cv::Point2d> norm;
  cv::undistortPoints(px, norm, K, D, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-14));
  cv::Mat Rm;
  cv::Rodrigues(pose.rvec, Rm);
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  cv::cv2eigen(Rm, R);
  cv::cv2eigen(pose.tvec, t);
  const Eigen::Vector3d C = -R.transpose() * t;
  std::vector<Eigen::Vector2d> out;
  out.reserve(norm.size());
  for (const auto& n : norm) {
    const Eigen::Vector3d dir = R.transpose() * Eigen::Vector3d(n.x, n.y, 1.0);
    const double s = -C.z() / dir.z();
    out.push_back((C + s * dir).head<2>());
  }
  return out;
}

double reprojection_rms(const std::vector<cv::Point3d>& obj, const std::vector<cv::Point2d>& img, const Pose& pose,
                        const cv::Mat& K, const cv::Mat& D, std::vector<double>* per_point = nullptr) {
  std::vector<cv::Point2d> proj;
  cv::projectPoints(obj, pose.rvec, pose.tvec, K, D, proj);
  double ss = 0;
  if (per_point) per_point->clear();
  for (size_t i = 0; i < obj.size(); ++i) {
    const double e2 = std::pow(proj[i].x - img[i].x, 2) + std::pow(proj[i].y - img[i].y, 2);
    ss += e2;
    if (per_point) per_point->push_back(std::sqrt(e2));
  }
  return std::sqrt(ss / std::max<size_t>(1, obj.size()));
}

}  // namespace

std::array<Eigen::Vector2d, 4> tag_corners_mm(const RegistrationTag& t) {
  const double h = 0.5 * t.size_mm;
  const Eigen::Vector2d c = t.center_mm;
  return {c + Eigen::Vector2d(-h, -h), c + Eigen::Vector2d(h, -h), c + Eigen::Vector2d(h, h), c + Eigen::Vector2d(-h, h)};
}

const char* to_string(SheetPlacement p) {
  switch (p) {
    case SheetPlacement::normal: return "normal";
    case SheetPlacement::turned_around: return "turned_around";
    case SheetPlacement::mirrored: return "mirrored";
    case SheetPlacement::not_found: return "not_found";
  }
  return "?";
}

RegistrationResult estimate_offset(const std::vector<DetectedTag>& detections, const CameraModel& cam, const TagLayout& frame,
                                   const TagLayout& sheet, const RegistrationOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  RegistrationResult r;
  r.detections = detections;
  std::set<int> seen;
  for (const auto& d : detections) seen.insert(d.id);
  for (const auto& t : frame.tags)
    if (!seen.count(t.id)) r.frame_tags_missing.push_back(t.id);
  for (const auto& t : sheet.tags)
    if (!seen.count(t.id)) r.sheet_tags_missing.push_back(t.id);
  for (const auto& d : detections)
    if (!frame.find(d.id) && !sheet.find(d.id)) r.unknown_tags.push_back(d.id);
  if (!r.frame_tags_missing.empty())
    r.warnings.push_back("frame tags not seen (occluded, dirty or out of view): " + id_list(r.frame_tags_missing));
  if (!r.sheet_tags_missing.empty())
    r.warnings.push_back("sheet tags not seen (occluded, covered or out of view): " + id_list(r.sheet_tags_missing));
  if (!r.unknown_tags.empty())
    r.warnings.push_back("tags in neither layout: " + id_list(r.unknown_tags) +
                         " (the sheet of another print, or a frame.json that lacks them?)");
  auto finish = [&]() {
    r.estimate_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return r;
  };

  cv::Mat K, D;
  cv::eigen2cv(cam.camera_matrix, K);
  D = (cv::Mat_<double>(1, 5) << cam.distortion[0], cam.distortion[1], cam.distortion[2], cam.distortion[3], cam.distortion[4]);

  // 1. The camera's pose from the frame tags.
  std::vector<const DetectedTag*> frame_dets, sheet_dets;
  for (const auto& d : detections) {
    if (frame.find(d.id)) frame_dets.push_back(&d);
    else if (sheet.find(d.id)) sheet_dets.push_back(&d);
  }
  if (static_cast<int>(frame_dets.size()) < o.min_frame_tags) {
    r.error = "only " + std::to_string(frame_dets.size()) + " of the " + std::to_string(frame.tags.size()) +
              " frame tags seen (need " + std::to_string(o.min_frame_tags) + ")" +
              (r.frame_tags_missing.empty() ? "" : ": missing " + id_list(r.frame_tags_missing)) +
              "; clear the view of the clamp frame's tags";
    return finish();
  }
  Pose pose;
  std::vector<cv::Point3d> fobj;
  std::vector<cv::Point2d> fimg;
  std::vector<int> fid;
  auto collect_frame = [&]() {
    fobj.clear(), fimg.clear(), fid.clear();
    for (const DetectedTag* d : frame_dets) {
      const RegistrationTag& t = *frame.find(d->id);
      const auto c = tag_corners_mm(t);
      const double z = o.use_tag_heights ? t.z_mm : 0.0;
      for (int k = 0; k < 4; ++k) {
        fobj.emplace_back(c[k].x(), c[k].y(), z);
        fimg.emplace_back(d->corners_px[k].x(), d->corners_px[k].y());
        fid.push_back(d->id);
      }
    }
  };
  std::vector<double> per_corner;
  for (int round = 0;; ++round) {
    collect_frame();
    if (!cv::solvePnP(fobj, fimg, K, D, pose.rvec, pose.tvec, false, cv::SOLVEPNP_SQPNP)) {
      r.error = "the camera's pose cannot be found from the frame tags " + id_list(fid) + ": check frame.json against the frame";
      return finish();
    }
    cv::solvePnPRefineLM(fobj, fimg, K, D, pose.rvec, pose.tvec,
                         cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-12));
    r.frame_reprojection_px = reprojection_rms(fobj, fimg, pose, K, D, &per_corner);
    // A frame tag that disagrees with the rest (moved, mis-surveyed): drop the worst, once per
    // round, while enough remain.
    if (r.frame_reprojection_px <= o.max_frame_reprojection_px / 2 || static_cast<int>(frame_dets.size()) <= o.min_frame_tags ||
        round >= 3)
      break;
    size_t worst = 0;
    double worst_e = -1;
    for (size_t i = 0; i < frame_dets.size(); ++i) {
      double e = 0;
      for (int k = 0; k < 4; ++k) e += per_corner[i * 4 + k] * per_corner[i * 4 + k];
      if (e > worst_e) worst_e = e, worst = i;
    }
    r.warnings.push_back("frame tag " + std::to_string(frame_dets[worst]->id) + " does not agree with the others (" +
                         std::to_string(std::sqrt(worst_e / 4)) + " px): left out; has it moved? re-survey frame.json");
    frame_dets.erase(frame_dets.begin() + static_cast<long>(worst));
  }
  if (r.frame_reprojection_px > o.max_frame_reprojection_px) {
    r.error = "the frame tags do not fit one camera pose (" + std::to_string(r.frame_reprojection_px) +
              " px rms): check frame.json's positions and heights and the camera calibration";
    return finish();
  }
  {
    cv::Mat Rm;
    cv::Rodrigues(pose.rvec, Rm);
    cv::cv2eigen(Rm, r.R_camera);
    cv::cv2eigen(pose.tvec, r.t_camera);
    r.pose_ok = true;
  }
  for (size_t i = 0; i < frame_dets.size(); ++i) {
    TagResidual tr;
    tr.id = frame_dets[i]->id;
    tr.frame = true;
    tr.measured = frame_dets[i]->center_px;
    double e = 0;
    for (int k = 0; k < 4; ++k) e += per_corner[i * 4 + k] * per_corner[i * 4 + k];
    tr.residual = std::sqrt(e / 4);
    std::vector<cv::Point2d> pc;
    const RegistrationTag& t = *frame.find(tr.id);
    cv::projectPoints(std::vector<cv::Point3d>{{t.center_mm.x(), t.center_mm.y(), o.use_tag_heights ? t.z_mm : 0.0}},
                      pose.rvec, pose.tvec, K, D, pc);
    tr.expected = {pc[0].x, pc[0].y};
    r.residuals.push_back(tr);
    r.frame_tags_used.push_back(tr.id);
  }

  // 2-3. Sheet corners on the sheet plane, the rigid fit, outliers dropped.
  if (static_cast<int>(sheet_dets.size()) < o.min_sheet_tags) {
    r.placement = SheetPlacement::not_found;
    r.error = "only " + std::to_string(sheet_dets.size()) + " of the " + std::to_string(sheet.tags.size()) +
              " sheet tags seen (need " + std::to_string(o.min_sheet_tags) +
              "): is the sheet in place, print side up, and registration.json the one of this print?";
    return finish();
  }
  std::vector<cv::Point2d> spx;
  for (const DetectedTag* d : sheet_dets)
    for (int k = 0; k < 4; ++k) spx.emplace_back(d->corners_px[k].x(), d->corners_px[k].y());
  std::vector<bool> used(sheet_dets.size(), true);
  auto fit_with = [&](const Pose& ps, const std::vector<bool>& use, std::vector<Eigen::Vector2d>* measured_out) {
    const auto q_all = on_sheet_plane(spx, cam, ps);
    std::vector<Eigen::Vector2d> p, q;
    for (size_t i = 0; i < sheet_dets.size(); ++i) {
      if (!use[i]) continue;
      const auto c = tag_corners_mm(*sheet.find(sheet_dets[i]->id));
      for (int k = 0; k < 4; ++k) p.push_back(c[k]), q.push_back(q_all[i * 4 + k]);
    }
    if (measured_out) *measured_out = q_all;
    return fit_rigid(p, q);
  };
  std::vector<Eigen::Vector2d> measured;
  Rigid fit;
  std::vector<double> tag_rms(sheet_dets.size());
  for (;;) {
    fit = fit_with(pose, used, &measured);
    size_t worst = 0;
    double worst_e = -1;
    int n_used = 0;
    for (size_t i = 0; i < sheet_dets.size(); ++i) {
      const auto c = tag_corners_mm(*sheet.find(sheet_dets[i]->id));
      double e = 0;
      for (int k = 0; k < 4; ++k) e += (fit.apply(c[k]) - measured[i * 4 + k]).squaredNorm();
      tag_rms[i] = std::sqrt(e / 4);
      if (used[i]) {
        ++n_used;
        if (tag_rms[i] > worst_e) worst_e = tag_rms[i], worst = i;
      }
    }
    if (worst_e <= o.max_tag_residual_mm || n_used <= o.min_sheet_tags) break;
    used[worst] = false;
    r.warnings.push_back("sheet tag " + std::to_string(sheet_dets[worst]->id) + " is " + std::to_string(worst_e) +
                         " mm from where the others put it: left out (a tag drawn elsewhere, a crease, or a lifted sheet?)");
  }
  double ss = 0;
  int n_corners = 0;
  for (size_t i = 0; i < sheet_dets.size(); ++i) {
    TagResidual tr;
    tr.id = sheet_dets[i]->id;
    tr.used = used[i];
    const RegistrationTag& t = *sheet.find(tr.id);
    tr.expected = fit.apply(t.center_mm);
    tr.measured = 0.25 * (measured[i * 4] + measured[i * 4 + 1] + measured[i * 4 + 2] + measured[i * 4 + 3]);
    tr.residual = tag_rms[i];
    r.residuals.push_back(tr);
    if (used[i]) {
      r.sheet_tags_used.push_back(tr.id);
      ss += 4 * tag_rms[i] * tag_rms[i];
      n_corners += 4;
    }
  }
  r.rms_sheet_residual_mm = std::sqrt(ss / n_corners);
  r.dx_mm = fit.d.x();
  r.dy_mm = fit.d.y();
  r.rotation_deg = fit.theta * kDeg;

  // 4. Uncertainty. The fit's: sigma^2 (J^T J)^-1 over (theta, dx, dy), J the corners' derivatives.
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  {
    Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
    for (size_t i = 0; i < sheet_dets.size(); ++i) {
      if (!used[i]) continue;
      for (const auto& c : tag_corners_mm(*sheet.find(sheet_dets[i]->id))) {
        const Eigen::Vector2d rp = Rigid{fit.theta, {0, 0}}.apply(c);
        Eigen::Matrix<double, 2, 3> J;
        J << -rp.y(), 1, 0, rp.x(), 0, 1;
        JtJ += J.transpose() * J;
      }
    }
    const double dof = std::max(1, 2 * n_corners - 3);
    cov += (ss / dof) * JtJ.inverse();
  }
  // The pose's: its covariance from the frame corners' reprojection, carried through by
  // central differences of the whole sheet-plane-and-fit step.
  {
    collect_frame();
    std::vector<cv::Point2d> proj;
    cv::Mat jac;
    cv::projectPoints(fobj, pose.rvec, pose.tvec, K, D, proj, jac);
    Eigen::MatrixXd Jp;
    cv::cv2eigen(jac.colRange(0, 6), Jp);
    const double dof = std::max<double>(1, 2.0 * fobj.size() - 6);
    const double s2 = r.frame_reprojection_px * r.frame_reprojection_px * 2.0 * fobj.size() / dof / 2.0;  // per coordinate
    const Eigen::MatrixXd JtJ = Jp.transpose() * Jp;
    Eigen::Matrix<double, 6, 6> pose_cov = s2 * JtJ.inverse();
    Eigen::Matrix<double, 3, 6> Jo;
    for (int k = 0; k < 6; ++k) {
      const double h = k < 3 ? 1e-6 : 1e-4;
      Pose a{pose.rvec.clone(), pose.tvec.clone()}, b{pose.rvec.clone(), pose.tvec.clone()};
      (k < 3 ? a.rvec : a.tvec).at<double>(k % 3) += h;
      (k < 3 ? b.rvec : b.tvec).at<double>(k % 3) -= h;
      const Rigid fa = fit_with(a, used, nullptr), fb = fit_with(b, used, nullptr);
      Jo(0, k) = std::remainder(fa.theta - fb.theta, 2 * std::numbers::pi) / (2 * h);
      Jo(1, k) = (fa.d.x() - fb.d.x()) / (2 * h);
      Jo(2, k) = (fa.d.y() - fb.d.y()) / (2 * h);
    }
    cov += Jo * pose_cov * Jo.transpose();
  }
  r.sigma_rotation_deg = std::sqrt(std::max(0.0, cov(0, 0))) * kDeg;
  r.sigma_dx_mm = std::sqrt(std::max(0.0, cov(1, 1)));
  r.sigma_dy_mm = std::sqrt(std::max(0.0, cov(2, 2)));
  for (const auto& t : sheet.tags) r.max_displacement_mm = std::max(r.max_displacement_mm, (fit.apply(t.center_mm) - t.center_mm).norm());

  if (std::abs(r.rotation_deg) > 90) {
    r.placement = SheetPlacement::turned_around;
    r.error = "the sheet is turned around (rotated " + std::to_string(static_cast<int>(std::lround(r.rotation_deg))) +
              " deg): its far edge is at the operator; turn it by 180 degrees";
    return finish();
  }
  r.placement = SheetPlacement::normal;
  if (std::hypot(r.dx_mm, r.dy_mm) > o.max_offset_mm) {
    r.error = "the sheet is " + std::to_string(std::hypot(r.dx_mm, r.dy_mm)) +
              " mm away from where the print expects it: place it in the frame, or check registration.json and frame.json";
    return finish();
  }
  r.ok = true;
  return finish();
}

}  // namespace tf::vision
