#pragma once
// Synthetic camera images of a clamped, printed sheet, for the registration tests: a pinhole
// camera with OpenCV-model lens distortion looks down (tilted) at the platform; the clamp
// frame's top face, with its tags, sits frame_z_mm above the sheet plane and hides the sheet's
// edges; the sheet shows the print (a real print.png), displaced by a known rigid offset.
// Each camera pixel integrates supersample^2 rays; then optical blur, uneven lighting and
// sensor noise.
//
// Kept independent of the code under test: its own distortion inversion (Newton on the
// distortion polynomial), its own ray casting and its own tag rendering from the AprilTag
// library's codes.
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <Eigen/Dense>
#include <cmath>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <thread>
#include <vector>

#include "tf/sim/print/invert.hpp"
#include "tf/vision/registration.hpp"
#include "tf/vision/tag_sheets.hpp"

namespace tf::vision::test {

struct SceneOffset {
  double dx_mm = 0, dy_mm = 0, rotation_deg = 0;
  Eigen::Vector2d apply(const Eigen::Vector2d& p) const {
    const double a = rotation_deg * std::numbers::pi / 180, c = std::cos(a), s = std::sin(a);
    return {c * p.x() - s * p.y() + dx_mm, s * p.x() + c * p.y() + dy_mm};
  }
  Eigen::Vector2d inverse(const Eigen::Vector2d& q) const {
    const double a = -rotation_deg * std::numbers::pi / 180, c = std::cos(a), s = std::sin(a);
    const Eigen::Vector2d r = q - Eigen::Vector2d(dx_mm, dy_mm);
    return {c * r.x() - s * r.y(), s * r.x() + c * r.y()};
  }
};

struct Scene {
  CameraModel camera;                                    // the true camera
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();       // x_camera = R x_platform + t (mm)
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  const sim::Image* print = nullptr;                     // print.png as prepare wrote it (unmirrored)
  sim::PrintGeometry print_geometry;
  bool sheet_face_down = false;                          // seen through a transparent sheet: mirror image
  TagLayout frame;                                       // tags on the frame's top face
  double frame_z_mm = 5;                                 // the top face's height above the sheet plane
  SheetRect opening;                                     // the frame's inner edge (platform mm)
  SceneOffset offset;                                    // where the sheet lies
  int supersample = 3;
  double blur_sigma_px = 0.9;
  double noise_sigma = 2.5;                              // grey levels
  double light_min = 0.55;                               // darkest corner's share of the full light
  std::vector<int> occluded_tags;                        // a dark blob (a finger) over these tags
  unsigned seed = 1;
};

// Camera looking at the platform centre from `distance_mm`, tilted by tilt_x/tilt_y degrees
// about the platform's x / y axes, then turned by `roll_deg` about its optical axis.
inline void aim_camera(Scene& s, double distance_mm, double tilt_x_deg, double tilt_y_deg, double roll_deg,
                       const Eigen::Vector3d& look_at = Eigen::Vector3d::Zero()) {
  using Eigen::AngleAxisd;
  using Eigen::Vector3d;
  const double d2r = std::numbers::pi / 180;
  // Looking straight down: camera x = platform x, camera y = -platform y, camera z = -platform z.
  Eigen::Matrix3d down;
  down << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  const Eigen::Matrix3d tilt = (AngleAxisd(tilt_y_deg * d2r, Vector3d::UnitY()) * AngleAxisd(tilt_x_deg * d2r, Vector3d::UnitX())).toRotationMatrix();
  const Eigen::Matrix3d cam_to_plat = tilt * down.transpose() * AngleAxisd(roll_deg * d2r, Vector3d::UnitZ()).toRotationMatrix();
  const Vector3d centre = look_at + cam_to_plat * Vector3d(0, 0, -distance_mm);
  s.R = cam_to_plat.transpose();
  s.t = -s.R * centre;
}

inline Eigen::Vector2d distort(const CameraModel& c, const Eigen::Vector2d& n) {
  const double k1 = c.distortion[0], k2 = c.distortion[1], p1 = c.distortion[2], p2 = c.distortion[3], k3 = c.distortion[4];
  const double x = n.x(), y = n.y(), r2 = x * x + y * y;
  const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return {x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x), y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y};
}

// Projection of a platform point to distorted pixels (true camera).
inline Eigen::Vector2d project(const Scene& s, const Eigen::Vector3d& p) {
  const Eigen::Vector3d c = s.R * p + s.t;
  const Eigen::Vector2d d = distort(s.camera, c.head<2>() / c.z());
  const auto& K = s.camera.camera_matrix;
  return {K(0, 0) * d.x() + K(0, 1) * d.y() + K(0, 2), K(1, 1) * d.y() + K(1, 2)};
}

// Newton inversion of the distortion; also returns d(normalised)/d(distorted).
inline Eigen::Vector2d undistort(const CameraModel& c, const Eigen::Vector2d& d, Eigen::Matrix2d* inv_jac = nullptr) {
  Eigen::Vector2d n = d;
  Eigen::Matrix2d J;
  for (int it = 0; it < 30; ++it) {
    const Eigen::Vector2d f = distort(c, n) - d;
    const double h = 1e-7;
    J.col(0) = (distort(c, n + Eigen::Vector2d(h, 0)) - distort(c, n - Eigen::Vector2d(h, 0))) / (2 * h);
    J.col(1) = (distort(c, n + Eigen::Vector2d(0, h)) - distort(c, n - Eigen::Vector2d(0, h))) / (2 * h);
    const Eigen::Vector2d step = J.inverse() * f;
    n -= step;
    if (step.norm() < 1e-14) break;
  }
  if (inv_jac) *inv_jac = J.inverse();
  return n;
}

struct TagCodes {
  apriltag_family_t* fam = tag36h11_create();
  std::vector<image_u8_t*> images;
  TagCodes() { images.assign(fam->ncodes, nullptr); }
  ~TagCodes() {
    for (auto* im : images)
      if (im) image_u8_destroy(im);
    tag36h11_destroy(fam);
  }
  const image_u8_t* code(int id) {
    if (!images[id]) images[id] = apriltag_to_image(fam, id);
    return images[id];
  }
};

// The rendered image, 8-bit RGB (grey replicated).
inline sim::Image render(const Scene& s) {
  const int W = s.camera.width, H = s.camera.height, S = s.supersample;
  const auto& K = s.camera.camera_matrix;
  const Eigen::Matrix3d Rt = s.R.transpose();
  const Eigen::Vector3d C = -Rt * s.t;
  // Print as grey, ink levels of paper under a lamp: 255 -> 235, 0 -> 20.
  const auto& g = s.print_geometry;
  std::vector<float> print_grey(static_cast<size_t>(s.print->width) * s.print->height);
  for (size_t i = 0; i < print_grey.size(); ++i) {
    const auto* p = &s.print->rgb[i * 3];
    print_grey[i] = static_cast<float>(20 + (235.0 - 20) / 255 * (0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2]));
  }
  auto sample_print = [&](const Eigen::Vector2d& mm) -> double {
    Eigen::Vector2d px = g.pixel_of_mm(mm) - Eigen::Vector2d(0.5, 0.5);
    if (px.x() < 0 || px.y() < 0 || px.x() > s.print->width - 1.001 || px.y() > s.print->height - 1.001) return 30;
    const int x0 = static_cast<int>(px.x()), y0 = static_cast<int>(px.y());
    const double fx = px.x() - x0, fy = px.y() - y0;
    const float* r0 = &print_grey[static_cast<size_t>(y0) * s.print->width + x0];
    const float* r1 = r0 + s.print->width;
    return (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
  };
  TagCodes codes;
  for (const auto& t : s.frame.tags) codes.code(t.id);
  auto frame_value = [&](const Eigen::Vector2d& p) -> double {
    for (const auto& t : s.frame.tags) {
      const double module = t.size_mm / 8, half = 5 * module;
      const double lx = p.x() - (t.center_mm.x() - half), ly = (t.center_mm.y() + half) - p.y();
      if (lx < 0 || ly < 0 || lx >= 10 * module || ly >= 10 * module) continue;
      const image_u8_t* im = codes.code(t.id);
      return im->buf[static_cast<int>(ly / module) * im->stride + static_cast<int>(lx / module)] ? 235 : 20;
    }
    return 110;  // anodised aluminium
  };
  cv::Mat img(H, W, CV_32F);
  auto rows = [&](int y0, int y1) {
    for (int v = y0; v < y1; ++v)
      for (int u = 0; u < W; ++u) {
        const Eigen::Vector2d d((u - K(0, 2) - K(0, 1) * (v - K(1, 2)) / K(1, 1)) / K(0, 0), (v - K(1, 2)) / K(1, 1));
        Eigen::Matrix2d Ji;
        const Eigen::Vector2d n0 = undistort(s.camera, d, &Ji);
        double acc = 0;
        for (int a = 0; a < S; ++a)
          for (int b = 0; b < S; ++b) {
            const Eigen::Vector2d dd((b + 0.5) / S - 0.5, (a + 0.5) / S - 0.5);
            const Eigen::Vector2d n = n0 + Ji * Eigen::Vector2d(dd.x() / K(0, 0), dd.y() / K(1, 1));
            const Eigen::Vector3d dir = Rt * Eigen::Vector3d(n.x(), n.y(), 1);
            const Eigen::Vector3d pf = C + (s.frame_z_mm - C.z()) / dir.z() * dir;
            const bool on_frame = !s.opening.contains(pf.head<2>());
            if (on_frame) {
              acc += frame_value(pf.head<2>());
              continue;
            }
            const Eigen::Vector3d p0 = C + (-C.z()) / dir.z() * dir;
            Eigen::Vector2d q = s.offset.inverse(p0.head<2>());
            if (s.sheet_face_down) q.x() = -q.x();
            acc += sample_print(q);
          }
        img.at<float>(v, u) = static_cast<float>(acc / (S * S));
      }
  };
  std::thread th(rows, 0, H / 2);
  rows(H / 2, H);
  th.join();
  // Occluders: a dark blob over each named tag, a little larger than the tag.
  for (int id : s.occluded_tags) {
    const RegistrationTag* t = s.frame.find(id);
    Eigen::Vector3d c;
    double r;
    if (t) c = {t->center_mm.x(), t->center_mm.y(), s.frame_z_mm}, r = t->size_mm;
    else c = {0, 0, 0}, r = 0;
    (void)r;
    if (!t) continue;
    const Eigen::Vector2d px = project(s, c);
    cv::circle(img, cv::Point(static_cast<int>(px.x()), static_cast<int>(px.y())), static_cast<int>(0.9 * t->size_mm * K(0, 0) / (s.R * c + s.t).z()),
               cv::Scalar(45), cv::FILLED, cv::LINE_AA);
  }
  cv::GaussianBlur(img, img, cv::Size(0, 0), s.blur_sigma_px);
  // Light falling off across the field (a lamp to one side) and toward the corners.
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const double x = (u - W / 2.0) / W, y = (v - H / 2.0) / H;
      const double light = s.light_min + (1 - s.light_min) * std::clamp(0.75 + 0.5 * x - 0.3 * y - 1.2 * (x * x + y * y), 0.0, 1.0);
      img.at<float>(v, u) *= static_cast<float>(light);
    }
  cv::Mat noise(H, W, CV_32F);
  cv::RNG rng(s.seed);
  rng.fill(noise, cv::RNG::NORMAL, 0, s.noise_sigma);
  img += noise;
  sim::Image out;
  out.width = W;
  out.height = H;
  out.rgb.resize(static_cast<size_t>(W) * H * 3);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const auto q = static_cast<std::uint8_t>(std::clamp(std::lround(img.at<float>(v, u)), 0L, 255L));
      std::uint8_t* o = &out.rgb[(static_cast<size_t>(v) * W + u) * 3];
      o[0] = o[1] = o[2] = q;
    }
  return out;
}

// Occluder for a sheet tag: give its platform position (where the sheet tag currently lies).
inline void occlude_at(sim::Image& im, const Scene& s, const Eigen::Vector2d& platform_mm, double radius_mm) {
  const Eigen::Vector3d c(platform_mm.x(), platform_mm.y(), 0);
  const Eigen::Vector2d px = project(s, c);
  const double r = radius_mm * s.camera.camera_matrix(0, 0) / (s.R * c + s.t).z();
  for (int v = std::max(0, static_cast<int>(px.y() - r)); v < std::min(im.height, static_cast<int>(px.y() + r) + 1); ++v)
    for (int u = std::max(0, static_cast<int>(px.x() - r)); u < std::min(im.width, static_cast<int>(px.x() + r) + 1); ++u)
      if (std::hypot(u - px.x(), v - px.y()) <= r) {
        std::uint8_t* o = &im.rgb[(static_cast<size_t>(v) * im.width + u) * 3];
        o[0] = o[1] = o[2] = 40;
      }
}

// A 1920 x 1080 camera seeing about 300 mm across at distance_mm, with barrel distortion.
inline CameraModel hd_camera(double distance_mm = 420, double field_mm = 300) {
  CameraModel c;
  c.width = 1920;
  c.height = 1080;
  const double f = c.width * distance_mm / field_mm;
  c.camera_matrix << f, 0, 962.3, 0, f * 1.0005, 536.8, 0, 0, 1;
  c.distortion << -0.11, 0.06, 0.0008, -0.0005, -0.01;
  c.source = "camera.json";
  return c;
}

}  // namespace tf::vision::test

namespace tf::vision::test {

// A print made without prepare: white sheet, a coloured checker of `checker_mm` squares in the
// forming area (clutter for the detector), the registration tags drawn as prepare draws them.
inline sim::Image synthetic_print(double sheet_w, double sheet_l, double clamp_overlap_mm, double dpi, double checker_mm,
                                  TagLayout& tags_out) {
  const auto g = sim::PrintGeometry::for_sheet(sheet_w, sheet_l, dpi);
  sim::Image print;
  print.width = g.width_px;
  print.height = g.height_px;
  print.rgb.assign(static_cast<size_t>(g.width_px) * g.height_px * 3, 255);
  TagLayoutOptions to;
  to.clamp_overlap_mm = clamp_overlap_mm;
  const SheetRect fa = forming_area(sheet_w, sheet_l, to);
  for (int r = 0; r < g.height_px; ++r)
    for (int c = 0; c < g.width_px; ++c) {
      const Eigen::Vector2d p = g.pixel_centre_mm(c, r);
      if (!fa.contains(p)) continue;
      const bool k = (static_cast<int>(std::floor(p.x() / checker_mm)) + static_cast<int>(std::floor(p.y() / checker_mm))) & 1;
      std::uint8_t* px = &print.rgb[(static_cast<size_t>(r) * g.width_px + c) * 3];
      px[0] = k ? 200 : 40, px[1] = k ? 60 : 160, px[2] = k ? 30 : 90;
    }
  tags_out.tags = layout_registration_tags(sheet_w, sheet_l, to);
  tags_out.source = "registration.json";
  draw_registration_tags(print, g, tags_out.tags);
  return print;
}

}  // namespace tf::vision::test
