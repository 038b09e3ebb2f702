#include "tf/sim/forming/thickness_map.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "tf/sim/error.hpp"

namespace tf::sim {

ThicknessScale thickness_scale(const Eigen::VectorXd& thickness_m) {
  if (thickness_m.size() == 0) throw Error("thickness map: no thickness values");
  std::vector<double> t(thickness_m.data(), thickness_m.data() + thickness_m.size());
  std::sort(t.begin(), t.end());
  ThicknessScale sc;
  sc.min_mm = t.front() * 1e3;
  sc.max_mm = t.back() * 1e3;
  // The bar ends at the largest value of the thinnest 99.5 % of the faces when the few thickest
  // lie beyond twice its range: one crushed triangle must not turn the whole map dark blue.
  const double p995 = t[static_cast<size_t>(0.995 * (t.size() - 1))] * 1e3;
  sc.top_mm = sc.max_mm;
  if (sc.max_mm - sc.min_mm > 2 * (p995 - sc.min_mm) && p995 > sc.min_mm) sc.top_mm = p995;
  for (double v : t) sc.clipped_faces += v * 1e3 > sc.top_mm;
  return sc;
}

Image render_thickness_map(const FormingResult& r, int width_px, const std::vector<ThicknessMark>& marks) {
  if (r.F.rows() == 0 || r.thickness_m.size() != r.F.rows())
    throw Error("thickness map: the forming result has no faces or no thickness per face");
  const Eigen::Vector2d lo = r.flat_mm.colwise().minCoeff().transpose();
  const Eigen::Vector2d hi = r.flat_mm.colwise().maxCoeff().transpose();
  const double scale = (width_px - 40) / std::max(1e-9, hi.x() - lo.x());  // px per mm
  const int sheet_h = static_cast<int>((hi.y() - lo.y()) * scale) + 40;
  const int legend_w = 170;
  const int W = width_px + legend_w, H = std::max(sheet_h, 320);
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  const ThicknessScale sc = thickness_scale(r.thickness_m);
  const double tmin = sc.min_mm, tmax = sc.top_mm;
  const double span = std::max(1e-9, tmax - tmin);
  // Colour table: OpenCV's turbo map over 256 levels.
  cv::Mat levels(256, 1, CV_8UC1);
  for (int i = 0; i < 256; ++i) levels.at<unsigned char>(i) = static_cast<unsigned char>(i);
  cv::Mat lut;
  cv::applyColorMap(levels, lut, cv::COLORMAP_TURBO);
  auto colour = [&](double t_mm) {
    const int i = std::clamp(static_cast<int>((t_mm - tmin) / span * 255.0 + 0.5), 0, 255);
    const cv::Vec3b c = lut.at<cv::Vec3b>(i);
    return cv::Scalar(c[0], c[1], c[2]);
  };
  // Flat sheet: x right, y up (away from the operator), as seen from above.
  auto px = [&](int v) {
    return cv::Point(static_cast<int>(20 + (r.flat_mm(v, 0) - lo.x()) * scale + 0.5),
                     static_cast<int>(20 + (hi.y() - r.flat_mm(v, 1)) * scale + 0.5));
  };
  for (int f = 0; f < r.F.rows(); ++f) {
    const cv::Point pts[3] = {px(r.F(f, 0)), px(r.F(f, 1)), px(r.F(f, 2))};
    cv::fillConvexPoly(img, pts, 3, colour(r.thickness_m[f] * 1e3), cv::LINE_AA);
  }
  // Marks: hatched faces (every other pixel row in the mark's colour, so the thickness still
  // shows), a ring around the region and its label.
  for (const ThicknessMark& m : marks) {
    if (m.faces.empty()) continue;
    const cv::Scalar c(255 * m.rgb.z(), 255 * m.rgb.y(), 255 * m.rgb.x());
    cv::Mat mask(H, W, CV_8UC1, cv::Scalar(0));
    cv::Point2d sum(0, 0);
    int n = 0;
    for (int f : m.faces) {
      if (f < 0 || f >= r.F.rows()) continue;
      const cv::Point pts[3] = {px(r.F(f, 0)), px(r.F(f, 1)), px(r.F(f, 2))};
      cv::fillConvexPoly(mask, pts, 3, cv::Scalar(255));
      for (const cv::Point& p : pts) sum += cv::Point2d(p.x, p.y);
      n += 3;
    }
    for (int y = 0; y < H; y += 2)
      for (int x = 0; x < W; ++x)
        if (mask.at<unsigned char>(y, x)) img.at<cv::Vec3b>(y, x) = cv::Vec3b(c[0], c[1], c[2]);
    std::vector<std::vector<cv::Point>> outline;
    cv::findContours(mask, outline, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    cv::drawContours(img, outline, -1, c, 1, cv::LINE_AA);
    if (n == 0) continue;
    const cv::Point centre(static_cast<int>(sum.x / n), static_cast<int>(sum.y / n));
    const cv::Rect box = cv::boundingRect(mask);
    const int radius = std::max(8, static_cast<int>(0.6 * std::hypot(box.width, box.height)));
    cv::circle(img, centre, radius, c, 2, cv::LINE_AA);
    if (!m.label.empty())
      cv::putText(img, m.label, centre + cv::Point(radius + 3, 0), cv::FONT_HERSHEY_SIMPLEX, 0.45, c, 1, cv::LINE_AA);
  }
  // Legend: a vertical bar from min (bottom) to max (top) with five labels in mm.
  const int bx = width_px + 20, by0 = 40, by1 = H - 40, bw = 30;
  for (int y = by0; y <= by1; ++y) {
    const double t = tmax - (y - by0) / double(by1 - by0) * span;
    cv::line(img, {bx, y}, {bx + bw, y}, colour(t));
  }
  cv::rectangle(img, {bx, by0}, {bx + bw, by1}, cv::Scalar(0, 0, 0));
  for (int k = 0; k <= 4; ++k) {
    const double t = tmax - k / 4.0 * span;
    const int y = by0 + static_cast<int>(k / 4.0 * (by1 - by0));
    char buf[48];
    std::snprintf(buf, sizeof buf, "%s%.3f mm", k == 0 && sc.clipped_faces > 0 ? ">= " : "", t);
    cv::line(img, {bx + bw, y}, {bx + bw + 5, y}, cv::Scalar(0, 0, 0));
    cv::putText(img, buf, {bx + bw + 8, y + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  cv::putText(img, "thickness", {bx - 5, 25}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  if (sc.clipped_faces > 0) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "max %.3f mm", sc.max_mm);
    cv::putText(img, buf, {bx - 5, H - 22}, cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    std::snprintf(buf, sizeof buf, "(%d faces above)", sc.clipped_faces);
    cv::putText(img, buf, {bx - 5, H - 7}, cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  Image out;
  out.width = W;
  out.height = H;
  out.rgb.resize(static_cast<size_t>(W) * H * 3);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const cv::Vec3b c = img.at<cv::Vec3b>(y, x);  // BGR
      unsigned char* p = &out.rgb[(static_cast<size_t>(y) * W + x) * 3];
      p[0] = c[2];
      p[1] = c[1];
      p[2] = c[0];
    }
  return out;
}

}  // namespace tf::sim
