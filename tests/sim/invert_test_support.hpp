#pragma once
// Sheets and models for the print tests whose expected values come from formulas: a regular
// flat sheet grid with a closed-form deformation, height-field models with UVs, a checker.
#include <Eigen/Core>
#include <cmath>
#include <string>

#include "tf/sim/mesh/mesh.hpp"
#include "tf/sim/print/invert.hpp"

namespace tf::sim {

inline constexpr double kSheetW = 240, kSheetL = 260;  // mm

// A regular flat sheet grid (mm) with the formed position given by `deform` (mm in, mm out).
template <class Deform>
SheetCorrespondence sheet_grid(double step_mm, Deform deform) {
  const int nx = static_cast<int>(std::lround(kSheetW / step_mm)), ny = static_cast<int>(std::lround(kSheetL / step_mm));
  SheetCorrespondence s;
  s.flat_mm.resize((nx + 1) * (ny + 1), 2);
  s.formed_m.resize((nx + 1) * (ny + 1), 3);
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      const int v = j * (nx + 1) + i;
      const Eigen::Vector2d p(-kSheetW / 2 + i * kSheetW / nx, -kSheetL / 2 + j * kSheetL / ny);
      s.flat_mm.row(v) = p.transpose();
      s.formed_m.row(v) = 1e-3 * deform(p).transpose();
    }
  s.F.resize(2 * nx * ny, 3);
  int f = 0;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 1, d = c + 1;
      s.F.row(f++) << a, b, d;  // CCW seen from +z
      s.F.row(f++) << a, d, c;
    }
  return s;
}

inline Material material(std::string name, Eigen::Vector3d rgb, int texture, std::string path) {
  Material m;
  m.name = std::move(name);
  m.diffuse_rgb = rgb;
  m.texture = texture;
  m.texture_path = std::move(path);
  return m;
}

// A height field model z(x, y) over [-half, half]^2 (mm), UV u = (x + half) / (2 half),
// v = (y + half) / (2 half), one textured material.
template <class Height>
Mesh height_field(double half, int n, Height z, const Image& tex) {
  Mesh m;
  m.V.resize((n + 1) * (n + 1), 3);
  m.UV.resize((n + 1) * (n + 1), 2);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double x = -half + 2 * half * i / n, y = -half + 2 * half * j / n;
      m.V.row(j * (n + 1) + i) << 1e-3 * x, 1e-3 * y, 1e-3 * z(x, y);
      m.UV.row(j * (n + 1) + i) << (x + half) / (2 * half), (y + half) / (2 * half);
    }
  m.F.resize(2 * n * n, 3);
  int f = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      m.F.row(f++) << a, b, d;
      m.F.row(f++) << a, d, c;
    }
  m.FUV = m.F;
  m.textures = {tex};
  m.materials = {material("checker", {1, 1, 1}, 0, "checker.png")};
  m.face_material = Eigen::VectorXi::Zero(m.F.rows());
  m.source_path = "test-model.obj";
  return m;
}

inline Image checker(int px, int cells) {
  Image im;
  im.width = im.height = px;
  im.rgb.resize(static_cast<size_t>(px) * px * 3);
  for (int y = 0; y < px; ++y)
    for (int x = 0; x < px; ++x) {
      const bool white = ((x * cells / px) + (y * cells / px)) % 2 == 0;
      for (int k = 0; k < 3; ++k) im.rgb[(static_cast<size_t>(y) * px + x) * 3 + k] = white ? 255 : 0;
    }
  return im;
}


}  // namespace tf::sim
