// The software rasteriser of render.hpp: edge functions over each triangle's bounding box,
// a float z-buffer, perspective-correct attribute interpolation, rows split into bands that
// TBB renders in parallel (each band owns its rows, so no locks).
#include "tf/sim/print/render.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "tf/sim/error.hpp"

namespace tf::sim {

namespace {

constexpr int kBandRows = 16;

struct View {
  Eigen::Vector3d eye, right, up, forward;
  bool perspective;
  double focal_px;  // perspective: pixels per unit of x/z; orthographic: pixels per world unit
  double cx, cy;
};

View make_view(const Camera& c, int w, int h) {
  View v;
  v.eye = c.eye;
  v.forward = c.target - c.eye;
  if (v.forward.norm() <= 0 || !v.forward.allFinite()) throw Error("render: camera eye equals its target");
  v.forward.normalize();
  v.right = v.forward.cross(c.up);
  if (v.right.norm() < 1e-12) throw Error("render: camera up vector is parallel to the view direction");
  v.right.normalize();
  v.up = v.right.cross(v.forward);
  v.perspective = c.perspective;
  if (c.perspective) {
    if (!(c.fov_y_deg > 0 && c.fov_y_deg < 180)) throw Error("render: fov_y_deg must be in (0, 180)");
    v.focal_px = 0.5 * h / std::tan(0.5 * c.fov_y_deg * M_PI / 180.0);
  } else {
    if (!(c.ortho_height > 0)) throw Error("render: ortho_height must be > 0");
    v.focal_px = h / c.ortho_height;
  }
  v.cx = 0.5 * w;
  v.cy = 0.5 * h;
  return v;
}

struct ScreenVertex {
  double x, y, z;  // pixels (x right, y down), z = depth along the view axis
  bool valid;
};

}  // namespace

namespace {
// Bilinear weights of the four texels around UV (wrapped), handed to `texel(index, weight)`.
template <typename F>
void bilinear_texels(const Image& im, double u, double v, F&& texel) {
  u -= std::floor(u);
  v -= std::floor(v);
  const double x = u * im.width - 0.5;
  const double y = (1.0 - v) * im.height - 0.5;
  const double fx0 = std::floor(x), fy0 = std::floor(y);
  const double fx = x - fx0, fy = y - fy0;
  auto wrap = [](int i, int n) { return ((i % n) + n) % n; };
  const int xa = wrap(static_cast<int>(fx0), im.width), xb = wrap(static_cast<int>(fx0) + 1, im.width);
  const int ya = wrap(static_cast<int>(fy0), im.height), yb = wrap(static_cast<int>(fy0) + 1, im.height);
  texel(static_cast<size_t>(ya) * im.width + xa, (1 - fy) * (1 - fx));
  texel(static_cast<size_t>(ya) * im.width + xb, (1 - fy) * fx);
  texel(static_cast<size_t>(yb) * im.width + xa, fy * (1 - fx));
  texel(static_cast<size_t>(yb) * im.width + xb, fy * fx);
}
}  // namespace

Eigen::Vector3d sample_texture(const Image& im, double u, double v) {
  if (im.empty()) return {0.0, 0.0, 0.0};
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  bilinear_texels(im, u, v, [&](size_t i, double w) {
    for (int k = 0; k < 3; ++k) c(k) += w * im.rgb[3 * i + k];
  });
  return c / 255.0;
}

double sample_texture_alpha(const Image& im, const std::vector<std::uint8_t>& alpha, double u, double v) {
  if (im.empty() || alpha.size() != static_cast<size_t>(im.width) * im.height) return 1.0;
  double a = 0;
  bilinear_texels(im, u, v, [&](size_t i, double w) { a += w * alpha[i]; });
  return a / 255.0;
}

Camera frame_bounds(const Bounds& b, const Eigen::Vector3d& view_dir, const Eigen::Vector3d& up,
                    bool perspective, double aspect, double fov_y_deg) {
  Camera c;
  c.perspective = perspective;
  c.fov_y_deg = fov_y_deg;
  c.up = up;
  const Eigen::Vector3d centre = 0.5 * (b.min + b.max);
  const double radius = std::max(0.5 * b.size().norm(), 1e-9);
  const Eigen::Vector3d d = view_dir.normalized();
  c.target = centre;
  const double fill = 0.9;
  const double half_fov = 0.5 * fov_y_deg * M_PI / 180.0;
  const double half_fov_x = std::atan(std::tan(half_fov) * aspect);
  const double dist = radius / std::sin(std::min(half_fov, half_fov_x)) / fill;
  c.eye = centre - d * (perspective ? dist : 3.0 * radius);
  c.ortho_height = 2.0 * radius / fill / std::min(1.0, aspect);
  return c;
}

RenderMesh render_mesh_from(const Mesh& m) {
  RenderMesh r;
  r.V = m.V;
  r.F = m.F;
  if (m.has_uvs()) {
    r.UV = m.UV;
    r.FUV = m.FUV;
  }
  for (const Image& t : m.textures) r.textures.push_back(&t);
  const bool has_materials = m.face_material.size() == m.F.rows() && !m.materials.empty();
  if (has_materials) {
    r.face_rgb.resize(m.F.rows(), 3);
    r.face_texture = Eigen::VectorXi::Constant(m.F.rows(), -1);
    for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
      const int mi = m.face_material(f);
      if (mi < 0 || mi >= static_cast<int>(m.materials.size())) {
        r.face_rgb.row(f) = r.base_rgb.transpose();
        continue;
      }
      const Material& mat = m.materials[mi];
      r.face_rgb.row(f) = mat.diffuse_rgb.transpose();
      if (mat.texture >= 0 && mat.texture < static_cast<int>(m.textures.size()) &&
          !m.textures[mat.texture].empty())
        r.face_texture(f) = mat.texture;
    }
  }
  return r;
}

RenderResult render(const RenderMesh& mesh, const RenderOptions& o) {
  if (o.width <= 0 || o.height <= 0) throw Error("render: picture size must be positive");
  if (o.supersample < 1 || o.supersample > 8) throw Error("render: supersample must be 1..8");
  const Eigen::Index nv = mesh.V.rows(), nf = mesh.F.rows();
  if (mesh.vertex_rgb.rows() != 0 && mesh.vertex_rgb.rows() != nv)
    throw Error("render: vertex_rgb has " + std::to_string(mesh.vertex_rgb.rows()) + " rows for " +
                std::to_string(nv) + " vertices");
  if (mesh.face_rgb.rows() != 0 && mesh.face_rgb.rows() != nf)
    throw Error("render: face_rgb must have one row per face");
  if (mesh.FUV.rows() != 0 && mesh.FUV.rows() != nf) throw Error("render: FUV must have one row per face");
  if (mesh.face_texture.size() != 0 && mesh.face_texture.size() != nf)
    throw Error("render: face_texture must have one entry per face");
  for (Eigen::Index f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k)
      if (mesh.F(f, k) < 0 || mesh.F(f, k) >= nv)
        throw Error("render: face " + std::to_string(f) + " references missing vertex " +
                    std::to_string(mesh.F(f, k)));

  const int s = o.supersample;
  const int W = o.width * s, H = o.height * s;
  const View view = make_view(o.camera, W, H);

  std::vector<ScreenVertex> sv(nv);
  tbb::parallel_for(Eigen::Index(0), nv, [&](Eigen::Index i) {
    const Eigen::Vector3d p = mesh.V.row(i).transpose() - view.eye;
    const double xc = view.right.dot(p), yc = view.up.dot(p), zc = view.forward.dot(p);
    ScreenVertex& q = sv[i];
    q.z = zc;
    if (view.perspective) {
      q.valid = zc > 1e-9;
      const double inv = q.valid ? 1.0 / zc : 0.0;
      q.x = view.cx + xc * inv * view.focal_px;
      q.y = view.cy - yc * inv * view.focal_px;
    } else {
      q.valid = true;
      q.x = view.cx + xc * view.focal_px;
      q.y = view.cy - yc * view.focal_px;
    }
  });

  // Shading normals: per face, and area-weighted per vertex for smooth shading.
  Eigen::Matrix<double, Eigen::Dynamic, 3> fn(nf, 3);
  for (Eigen::Index f = 0; f < nf; ++f) {
    const Eigen::Vector3d a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)), c = mesh.V.row(mesh.F(f, 2));
    fn.row(f) = (b - a).cross(c - a).transpose();
  }
  Eigen::Matrix<double, Eigen::Dynamic, 3> vn;
  if (o.shade && o.smooth_normals) {
    vn.setZero(nv, 3);
    for (Eigen::Index f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k) vn.row(mesh.F(f, k)) += fn.row(f);
    for (Eigen::Index i = 0; i < nv; ++i) {
      const double n = vn.row(i).norm();
      if (n > 0) vn.row(i) /= n;
    }
  }
  for (Eigen::Index f = 0; f < nf; ++f) {
    const double n = fn.row(f).norm();
    if (n > 0) fn.row(f) /= n;
  }
  const Eigen::Vector3d light = o.light_dir.normalized();

  // Bin faces into row bands.
  const int nbands = (H + kBandRows - 1) / kBandRows;
  std::vector<std::vector<int>> bands(nbands);
  for (Eigen::Index f = 0; f < nf; ++f) {
    const ScreenVertex &a = sv[mesh.F(f, 0)], &b = sv[mesh.F(f, 1)], &c = sv[mesh.F(f, 2)];
    if (!a.valid || !b.valid || !c.valid) continue;
    const double ymin = std::min({a.y, b.y, c.y}), ymax = std::max({a.y, b.y, c.y});
    if (!(ymax >= 0 && ymin < H)) continue;
    const int b0 = std::max(0, static_cast<int>(std::floor(ymin)) / kBandRows);
    const int b1 = std::min(nbands - 1, static_cast<int>(std::floor(ymax)) / kBandRows);
    for (int bi = b0; bi <= b1; ++bi) bands[bi].push_back(static_cast<int>(f));
  }

  std::vector<float> zbuf(static_cast<size_t>(W) * H, std::numeric_limits<float>::infinity());
  std::vector<int> fbuf(static_cast<size_t>(W) * H, -1);
  std::vector<float> cbuf(static_cast<size_t>(W) * H * 3);
  const int checker = o.checker_px * s;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const size_t i = static_cast<size_t>(y) * W + x;
      const bool dark = checker > 0 && ((x / checker) + (y / checker)) % 2 == 1;
      for (int k = 0; k < 3; ++k) cbuf[3 * i + k] = static_cast<float>(dark ? 0.72 * o.background_rgb(k) : o.background_rgb(k));
    }

  tbb::parallel_for(0, nbands, [&](int bi) {
    const int row0 = bi * kBandRows, row1 = std::min(H, row0 + kBandRows);
    for (int f : bands[bi]) {
      const int i0 = mesh.F(f, 0), i1 = mesh.F(f, 1), i2 = mesh.F(f, 2);
      const ScreenVertex &a = sv[i0], &b = sv[i1], &c = sv[i2];
      const double area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
      if (std::abs(area) < 1e-18) continue;
      if (o.cull_back_faces && area > 0) continue;  // y points down: CCW in world is area < 0
      const int x0 = std::max(0, static_cast<int>(std::floor(std::min({a.x, b.x, c.x}))));
      const int x1 = std::min(W - 1, static_cast<int>(std::ceil(std::max({a.x, b.x, c.x}))));
      const int y0 = std::max(row0, static_cast<int>(std::floor(std::min({a.y, b.y, c.y}))));
      const int y1 = std::min(row1 - 1, static_cast<int>(std::ceil(std::max({a.y, b.y, c.y}))));
      if (x0 > x1 || y0 > y1) continue;
      const int tex = (mesh.face_texture.size() == nf) ? mesh.face_texture(f) : -1;
      const bool textured = tex >= 0 && tex < static_cast<int>(mesh.textures.size()) &&
                            mesh.textures[tex] && mesh.FUV.rows() == nf && mesh.FUV(f, 0) >= 0 &&
                            mesh.FUV(f, 1) >= 0 && mesh.FUV(f, 2) >= 0;
      const std::vector<std::uint8_t>* alpha =
          textured && tex < static_cast<int>(mesh.texture_alpha.size()) ? mesh.texture_alpha[tex] : nullptr;
      const bool alpha_test = alpha && !alpha->empty();
      const bool per_vertex = !textured && mesh.vertex_rgb.rows() == nv;
      Eigen::Vector3d flat_rgb = mesh.base_rgb;
      if (!textured && !per_vertex && mesh.face_rgb.rows() == nf) flat_rgb = mesh.face_rgb.row(f).transpose();
      // Perspective-correct weights: interpolate attribute / z and 1 / z.
      const double wa = view.perspective ? 1.0 / a.z : 1.0, wb = view.perspective ? 1.0 / b.z : 1.0,
                   wc = view.perspective ? 1.0 / c.z : 1.0;
      const double inv_area = 1.0 / area;
      for (int y = y0; y <= y1; ++y) {
        const double py = y + 0.5;
        for (int x = x0; x <= x1; ++x) {
          const double px = x + 0.5;
          double l0 = ((b.x - px) * (c.y - py) - (b.y - py) * (c.x - px)) * inv_area;
          double l1 = ((c.x - px) * (a.y - py) - (c.y - py) * (a.x - px)) * inv_area;
          double l2 = 1.0 - l0 - l1;
          if (l0 < 0 || l1 < 0 || l2 < 0) continue;
          // Depth: linear in screen space for orthographic, 1/z linear for perspective.
          double z;
          if (view.perspective) {
            const double iz = l0 * wa + l1 * wb + l2 * wc;
            z = 1.0 / iz;
            l0 *= wa * z;
            l1 *= wb * z;
            l2 = 1.0 - l0 - l1;
          } else {
            z = l0 * a.z + l1 * b.z + l2 * c.z;
          }
          const size_t idx = static_cast<size_t>(y) * W + x;
          if (!(z < zbuf[idx])) continue;
          Eigen::Vector2d uv(0, 0);
          if (textured) {
            uv = l0 * mesh.UV.row(mesh.FUV(f, 0)).transpose() + l1 * mesh.UV.row(mesh.FUV(f, 1)).transpose() +
                 l2 * mesh.UV.row(mesh.FUV(f, 2)).transpose();
            if (alpha_test && sample_texture_alpha(*mesh.textures[tex], *alpha, uv.x(), uv.y()) < 0.5) continue;
          }
          zbuf[idx] = static_cast<float>(z);
          fbuf[idx] = f;
          Eigen::Vector3d rgb;
          if (textured) {
            rgb = sample_texture(*mesh.textures[tex], uv.x(), uv.y());
          } else if (per_vertex) {
            rgb = l0 * mesh.vertex_rgb.row(i0).transpose() + l1 * mesh.vertex_rgb.row(i1).transpose() +
                  l2 * mesh.vertex_rgb.row(i2).transpose();
          } else {
            rgb = flat_rgb;
          }
          if (o.shade) {
            Eigen::Vector3d n = fn.row(f).transpose();
            if (vn.rows() == nv) {
              const Eigen::Vector3d m = l0 * vn.row(i0).transpose() + l1 * vn.row(i1).transpose() +
                                        l2 * vn.row(i2).transpose();
              if (m.norm() > 1e-12) n = m.normalized();
            }
            rgb *= o.ambient + (1.0 - o.ambient) * std::abs(n.dot(light));
          }
          for (int k = 0; k < 3; ++k) cbuf[3 * idx + k] = static_cast<float>(rgb(k));
        }
      }
    }
  });

  RenderResult out;
  out.image.width = o.width;
  out.image.height = o.height;
  out.image.rgb.resize(static_cast<size_t>(o.width) * o.height * 3);
  out.depth.resize(static_cast<size_t>(o.width) * o.height);
  out.face.resize(static_cast<size_t>(o.width) * o.height);
  tbb::parallel_for(0, o.height, [&](int y) {
    for (int x = 0; x < o.width; ++x) {
      double acc[3] = {0, 0, 0};
      for (int sy = 0; sy < s; ++sy)
        for (int sx = 0; sx < s; ++sx) {
          const size_t idx = static_cast<size_t>(y * s + sy) * W + (x * s + sx);
          for (int k = 0; k < 3; ++k) acc[k] += cbuf[3 * idx + k];
        }
      const size_t o_idx = static_cast<size_t>(y) * o.width + x;
      for (int k = 0; k < 3; ++k)
        out.image.rgb[3 * o_idx + k] =
            static_cast<std::uint8_t>(std::lround(std::clamp(acc[k] / (s * s), 0.0, 1.0) * 255.0));
      const size_t first = static_cast<size_t>(y * s) * W + x * s;
      out.depth[o_idx] = zbuf[first];
      out.face[o_idx] = fbuf[first];
    }
  });
  return out;
}

}  // namespace tf::sim
