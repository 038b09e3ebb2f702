#include "tf/sim/mold/example_molds.hpp"

#include <cmath>
#include <string>

#include "tf/sim/error.hpp"

namespace tf::sim {
namespace {

void require_positive(double v, const char* what) {
  if (!(v > 0) || !std::isfinite(v))
    throw Error(std::string(what) + " must be a positive number of millimetres, got " + std::to_string(v * 1e3));
}

}  // namespace

Mesh make_pyramid_mold(double base_m, double height_m) {
  require_positive(base_m, "pyramid base");
  require_positive(height_m, "pyramid height");
  const double h = 0.5 * base_m;
  Mesh m;
  m.V.resize(5, 3);
  m.V << -h, -h, 0,  //
      h, -h, 0,      //
      h, h, 0,       //
      -h, h, 0,      //
      0, 0, height_m;
  m.F.resize(6, 3);
  // Sides counter-clockwise seen from outside; the bottom faces down (-z).
  m.F << 0, 1, 4,  //
      1, 2, 4,     //
      2, 3, 4,     //
      3, 0, 4,     //
      0, 3, 2,     //
      0, 2, 1;
  m.source_path = "<pyramid>";
  return m;
}

Mesh make_hemisphere_mold(double radius_m, int segments, int rings) {
  require_positive(radius_m, "hemisphere radius");
  if (segments < 3) throw Error("hemisphere segments must be at least 3, got " + std::to_string(segments));
  if (rings < 1) throw Error("hemisphere rings must be at least 1, got " + std::to_string(rings));
  Mesh m;
  const int n_ring_vertices = segments * rings;  // rings 0 (equator) .. rings-1, then the pole
  const int pole = n_ring_vertices, centre = n_ring_vertices + 1;
  m.V.resize(n_ring_vertices + 2, 3);
  for (int r = 0; r < rings; ++r) {
    const double elevation = 0.5 * M_PI * r / rings;  // 0 at the equator
    for (int s = 0; s < segments; ++s) {
      const double azimuth = 2.0 * M_PI * s / segments;
      m.V.row(r * segments + s) << radius_m * std::cos(elevation) * std::cos(azimuth),
          radius_m * std::cos(elevation) * std::sin(azimuth), radius_m * std::sin(elevation);
    }
  }
  m.V.row(pole) << 0, 0, radius_m;
  m.V.row(centre) << 0, 0, 0;
  auto idx = [&](int r, int s) { return r * segments + (s % segments); };
  m.F.resize(2 * segments * rings, 3);
  int f = 0;
  for (int r = 0; r + 1 < rings; ++r)
    for (int s = 0; s < segments; ++s) {  // quads between ring r and r+1, outward normals
      m.F.row(f++) << idx(r, s), idx(r, s + 1), idx(r + 1, s + 1);
      m.F.row(f++) << idx(r, s), idx(r + 1, s + 1), idx(r + 1, s);
    }
  for (int s = 0; s < segments; ++s) m.F.row(f++) << idx(rings - 1, s), idx(rings - 1, s + 1), pole;
  for (int s = 0; s < segments; ++s) m.F.row(f++) << centre, idx(0, s + 1), idx(0, s);  // bottom, facing -z
  m.source_path = "<hemisphere>";
  return m;
}

}  // namespace tf::sim
