// stretch.hpp: area ratios per print pixel, their picture, and the density compensation.
#include "tf/sim/print/stretch.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include "print/sheet_raster.hpp"
#include "tf/sim/error.hpp"

namespace tf::sim {

namespace {

double srgb_to_linear(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }
double linear_to_srgb(double c) { return c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055; }

}  // namespace

StretchMap stretch_map(const SheetCorrespondence& sheet, const PrintGeometry& g, const std::vector<std::uint8_t>& covered) {
  if (sheet.flat_mm.rows() != sheet.formed_m.rows() || sheet.F.rows() == 0)
    throw Error("stretch map: the sheet has no triangles or its flat and formed vertices do not correspond");
  StretchMap m;
  m.geometry = g;
  m.ratio.assign(static_cast<size_t>(g.width_px) * g.height_px, 0.0f);
  // Per triangle: formed area (mm^2) / flat area (mm^2).
  std::vector<float> tri(sheet.F.rows(), 0.0f);
  for (Eigen::Index f = 0; f < sheet.F.rows(); ++f) {
    const Eigen::Vector2d a = sheet.flat_mm.row(sheet.F(f, 0)), b = sheet.flat_mm.row(sheet.F(f, 1)),
                          c = sheet.flat_mm.row(sheet.F(f, 2));
    const double flat = 0.5 * std::abs((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x());
    const Eigen::Vector3d A = sheet.formed_m.row(sheet.F(f, 0)), B = sheet.formed_m.row(sheet.F(f, 1)),
                          C = sheet.formed_m.row(sheet.F(f, 2));
    const double formed = 0.5 * (B - A).cross(C - A).norm() * 1e6;
    tri[f] = flat > 0 ? static_cast<float>(formed / flat) : 0.0f;
  }
  detail::for_each_sheet_pixel(
      sheet.F, sheet.flat_mm, g, [](int) { return true; },
      [&](int f, int x, int y, double, double, double) {
        m.ratio[static_cast<size_t>(y) * g.width_px + x] = tri[f];
        return true;
      },
      [](int, int) {});
  double sum = 0;
  long long n = 0;
  for (size_t i = 0; i < m.ratio.size(); ++i) {
    m.max_ratio = std::max(m.max_ratio, static_cast<double>(m.ratio[i]));
    if (i < covered.size() && covered[i] && m.ratio[i] > 0) {
      sum += m.ratio[i];
      ++n;
    }
  }
  m.mean_ratio_on_model = n > 0 ? sum / n : 0.0;
  return m;
}

Image render_stretch_map(const StretchMap& map, int width_px) {
  const PrintGeometry& g = map.geometry;
  if (map.ratio.size() != static_cast<size_t>(g.width_px) * g.height_px || g.width_px <= 0)
    throw Error("stretch map: the map does not match its print geometry");
  const int sw = std::max(16, width_px);
  const int sh = std::max(16, static_cast<int>(std::lround(sw * double(g.height_px) / g.width_px)));
  const int legend_w = 190, pad = 20;
  const int W = sw + 2 * pad + legend_w, H = std::max(sh + 2 * pad, 320);
  Image out;
  out.width = W;
  out.height = H;
  out.rgb.assign(static_cast<size_t>(W) * H * 3, 255);
  cv::Mat img(H, W, CV_8UC3, out.rgb.data());  // draws straight into `out`, in RGB order
  const double top = std::max(1.01, map.max_ratio);
  cv::Mat levels(256, 1, CV_8UC1);
  for (int i = 0; i < 256; ++i) levels.at<unsigned char>(i) = static_cast<unsigned char>(i);
  cv::Mat lut;
  cv::applyColorMap(levels, lut, cv::COLORMAP_TURBO);
  cv::cvtColor(lut, lut, cv::COLOR_BGR2RGB);
  auto colour = [&](double r) {
    const int i = std::clamp(static_cast<int>((r - 1.0) / (top - 1.0) * 255.0 + 0.5), 0, 255);
    return lut.at<cv::Vec3b>(i);
  };
  for (int y = 0; y < sh; ++y) {
    const int py = std::min(g.height_px - 1, static_cast<int>((y + 0.5) * g.height_px / sh));
    for (int x = 0; x < sw; ++x) {
      const int px = std::min(g.width_px - 1, static_cast<int>((x + 0.5) * g.width_px / sw));
      const float r = map.ratio[static_cast<size_t>(py) * g.width_px + px];
      img.at<cv::Vec3b>(pad + y, pad + x) = r > 0 ? colour(r) : cv::Vec3b(200, 200, 200);
    }
  }
  cv::rectangle(img, {pad - 1, pad - 1}, {pad + sw, pad + sh}, cv::Scalar(0, 0, 0));
  // Legend: ratio 1 at the bottom up to the largest ratio at the top, five labels.
  const int bx = sw + 2 * pad + 10, by0 = 55, by1 = H - 50, bw = 30;
  for (int y = by0; y <= by1; ++y) {
    const double r = top - (y - by0) / double(by1 - by0) * (top - 1.0);
    const cv::Vec3b c = colour(r);
    cv::line(img, {bx, y}, {bx + bw, y}, cv::Scalar(c[0], c[1], c[2]));
  }
  cv::rectangle(img, {bx, by0}, {bx + bw, by1}, cv::Scalar(0, 0, 0));
  for (int k = 0; k <= 4; ++k) {
    const double r = top - k / 4.0 * (top - 1.0);
    const int y = by0 + static_cast<int>(k / 4.0 * (by1 - by0));
    char buf[48];
    std::snprintf(buf, sizeof buf, "%.2f x", r);
    cv::line(img, {bx + bw, y}, {bx + bw + 5, y}, cv::Scalar(0, 0, 0));
    cv::putText(img, buf, {bx + bw + 8, y + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  cv::putText(img, "area ratio", {bx - 5, 18}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, "formed / flat", {bx - 5, 33}, cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, "grey: no sheet", {bx - 5, H - 25}, cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  return out;
}

double compensated_channel(double srgb, double r, const StretchCompensationOptions& o, bool* saturated) {
  if (saturated) *saturated = false;
  const double re = std::clamp(r, 1.0, o.max_ratio);
  const double R = srgb_to_linear(std::clamp(srgb, 0.0, 1.0));
  const double r_floor = std::pow(10.0, -o.d_max);
  if (R <= r_floor || R >= 1.0 || re == 1.0) return srgb;  // saturated, no toner, or not stretched
  double Rp = std::pow(R, re);
  if (Rp < r_floor) {
    Rp = r_floor;
    if (saturated) *saturated = true;
  }
  return linear_to_srgb(Rp);
}

StretchCompensationReport compensate_stretch(Image& image, const std::vector<std::uint8_t>& printed,
                                             const StretchMap& map, const StretchCompensationOptions& o) {
  const size_t n = static_cast<size_t>(map.geometry.width_px) * map.geometry.height_px;
  if (image.width != map.geometry.width_px || image.height != map.geometry.height_px || printed.size() != n ||
      map.ratio.size() != n || image.rgb.size() != 3 * n)
    throw Error("stretch compensation: the image, the printed mask and the stretch map differ in size");
  if (!(o.max_ratio >= 1.0) || !(o.d_max > 0))
    throw Error("stretch compensation: the largest compensated ratio must be >= 1 and the saturated density > 0");
  StretchCompensationReport rep;
  std::atomic<long long> changed{0}, saturated{0};
  std::vector<float> worst(static_cast<size_t>(map.geometry.height_px), 0.0f);
  tbb::parallel_for(0, map.geometry.height_px, [&](int y) {
    long long ch = 0, sat = 0;
    for (int x = 0; x < map.geometry.width_px; ++x) {
      const size_t i = static_cast<size_t>(y) * map.geometry.width_px + x;
      if (!printed[i] || map.ratio[i] <= 1.0f) continue;
      bool any = false;
      for (int k = 0; k < 3; ++k) {
        std::uint8_t& v = image.rgb[3 * i + k];
        bool s = false;
        const double c = compensated_channel(v / 255.0, map.ratio[i], o, &s);
        const auto nv = static_cast<std::uint8_t>(std::lround(std::clamp(c, 0.0, 1.0) * 255.0));
        if (nv != v) {
          worst[y] = std::max(worst[y], static_cast<float>(std::abs(int(nv) - int(v)) / 255.0));
          v = nv;
          any = true;
        }
        sat += s;
      }
      ch += any;
    }
    changed += ch;
    saturated += sat;
  });
  rep.pixels_changed = changed.load();
  rep.saturated_channels = saturated.load();
  for (float w : worst) rep.largest_change = std::max(rep.largest_change, static_cast<double>(w));
  return rep;
}

}  // namespace tf::sim
