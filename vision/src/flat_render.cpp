// flat_render.hpp: a scanline-free rasteriser (per face, its bounding box's pixel centres
// tested by barycentric coordinates), texture sampled at the interpolated per-corner UVs.
#include "flat_render.hpp"

#include <algorithm>
#include <cmath>

#include "tf/sim/error.hpp"

namespace tf::vision::detail {

namespace {

// Barycentric coordinates of p in triangle (a, b, c); false for a degenerate triangle.
bool barycentric(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c, const Eigen::Vector2d& p,
                 Eigen::Vector3d& w) {
  const double d = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
  if (std::abs(d) < 1e-14) return false;
  w[1] = ((p.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (p.y() - a.y())) / d;
  w[2] = ((b.x() - a.x()) * (p.y() - a.y()) - (p.x() - a.x()) * (b.y() - a.y())) / d;
  w[0] = 1.0 - w[1] - w[2];
  return true;
}

const sim::Image* face_texture(const sim::Mesh& m, Eigen::Index f) {
  if (m.face_material.size() != m.F.rows()) return m.textures.empty() ? nullptr : &m.textures[0];
  const int mi = m.face_material[f];
  if (mi < 0 || mi >= static_cast<int>(m.materials.size())) return nullptr;
  const int t = m.materials[mi].texture;
  return t >= 0 && t < static_cast<int>(m.textures.size()) ? &m.textures[t] : nullptr;
}

}  // namespace

FlatFrame flat_frame(const Eigen::Matrix<double, Eigen::Dynamic, 2>& flat, double pixel, int margin) {
  FlatFrame fr;
  const Eigen::Vector2d lo = flat.colwise().minCoeff(), hi = flat.colwise().maxCoeff();
  fr.pixel = pixel;
  fr.x0 = lo.x() - margin * pixel;
  fr.y1 = hi.y() + margin * pixel;
  fr.width = static_cast<int>(std::ceil((hi.x() - lo.x()) / pixel)) + 2 * margin + 1;
  fr.height = static_cast<int>(std::ceil((hi.y() - lo.y()) / pixel)) + 2 * margin + 1;
  return fr;
}

FlatRender render_flat(const sim::Mesh& m, const Eigen::Matrix<double, Eigen::Dynamic, 2>& flat, const FlatFrame& fr) {
  FlatRender out;
  out.bgr = cv::Mat(fr.height, fr.width, CV_8UC3, cv::Scalar(128, 128, 128));
  out.face = cv::Mat(fr.height, fr.width, CV_32S, cv::Scalar(-1));
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Eigen::Vector2d a = fr.to_px(flat.row(m.F(f, 0)).transpose()), b = fr.to_px(flat.row(m.F(f, 1)).transpose()),
                          c = fr.to_px(flat.row(m.F(f, 2)).transpose());
    const sim::Image* tex = face_texture(m, f);
    const bool has_uv = m.has_uvs() && m.FUV(f, 0) >= 0;
    if (!tex || !has_uv) ++out.untextured_faces;
    const int c0 = std::max(0, static_cast<int>(std::ceil(std::min({a.x(), b.x(), c.x()})))),
              c1 = std::min(fr.width - 1, static_cast<int>(std::floor(std::max({a.x(), b.x(), c.x()})))),
              r0 = std::max(0, static_cast<int>(std::ceil(std::min({a.y(), b.y(), c.y()})))),
              r1 = std::min(fr.height - 1, static_cast<int>(std::floor(std::max({a.y(), b.y(), c.y()}))));
    for (int r = r0; r <= r1; ++r)
      for (int col = c0; col <= c1; ++col) {
        Eigen::Vector3d w;
        if (!barycentric(a, b, c, {double(col), double(r)}, w) || w.minCoeff() < -1e-9) continue;
        out.face.at<int>(r, col) = static_cast<int>(f);
        if (!tex || !has_uv) continue;
        const Eigen::Vector2d uv = w[0] * m.UV.row(m.FUV(f, 0)).transpose() + w[1] * m.UV.row(m.FUV(f, 1)).transpose() +
                                   w[2] * m.UV.row(m.FUV(f, 2)).transpose();
        const Eigen::Vector3d rgb = tex->sample_bilinear(uv.x(), uv.y());
        cv::Vec3b& px = out.bgr.at<cv::Vec3b>(r, col);
        for (int k = 0; k < 3; ++k) px[2 - k] = static_cast<std::uint8_t>(std::lround(255.0 * std::clamp(rgb[k], 0.0, 1.0)));
      }
  }
  return out;
}

bool surface_point(const sim::Mesh& m, const Eigen::Matrix<double, Eigen::Dynamic, 2>& flat, const FlatFrame& fr,
                   const cv::Mat& face, const Eigen::Vector2d& p, Eigen::Vector3d& out) {
  const int pc = static_cast<int>(std::lround(p.x())), pr = static_cast<int>(std::lround(p.y()));
  int tried[9], ntried = 0;
  for (int ring = 0; ring <= 1; ++ring)
    for (int dr = -ring; dr <= ring; ++dr)
      for (int dc = -ring; dc <= ring; ++dc) {
        if (ring == 1 && dr == 0 && dc == 0) continue;
        const int r = pr + dr, c = pc + dc;
        if (r < 0 || c < 0 || r >= face.rows || c >= face.cols) continue;
        const int f = face.at<int>(r, c);
        if (f < 0 || std::find(tried, tried + ntried, f) != tried + ntried) continue;
        tried[ntried++] = f;
        Eigen::Vector3d w;
        const Eigen::Vector2d a = fr.to_px(flat.row(m.F(f, 0)).transpose()), b = fr.to_px(flat.row(m.F(f, 1)).transpose()),
                              c3 = fr.to_px(flat.row(m.F(f, 2)).transpose());
        if (!barycentric(a, b, c3, p, w) || w.minCoeff() < -1e-6) continue;
        out = w[0] * m.V.row(m.F(f, 0)).transpose() + w[1] * m.V.row(m.F(f, 1)).transpose() + w[2] * m.V.row(m.F(f, 2)).transpose();
        return true;
      }
  return false;
}

}  // namespace tf::vision::detail
