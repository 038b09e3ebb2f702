#pragma once
// The flat sheet's triangles over the print's pixel grid: every pixel whose centre lies in a
// triangle (edges shared by two triangles go to the first that claims the pixel), rows split
// into bands that TBB runs in parallel (each band owns its rows). The inversion and the stretch
// map walk the print with it.
#include <tbb/parallel_for.h>

#include <Eigen/Core>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <vector>

#include "tf/sim/mesh/mesh.hpp"
#include "tf/sim/print/invert.hpp"

namespace tf::sim::detail {

// begin(f) -> bool: false skips triangle f. pixel(f, x, y, l0, l1, l2) -> bool: true when the
// pixel is done (later triangles then skip it); l are the barycentric coordinates of the
// pixel centre. band_done(done, total) after each band, for progress.
template <typename Begin, typename Pixel, typename BandDone>
void for_each_sheet_pixel(const Faces& F, const Eigen::Matrix<double, Eigen::Dynamic, 2>& flat_mm,
                          const PrintGeometry& g, Begin&& begin, Pixel&& pixel, BandDone&& band_done) {
  constexpr int kBandRows = 32;
  const Eigen::Index nsv = flat_mm.rows();
  std::vector<Eigen::Vector2d> pv(nsv);
  for (Eigen::Index i = 0; i < nsv; ++i) pv[i] = g.pixel_of_mm(flat_mm.row(i).transpose());
  const int nbands = (g.height_px + kBandRows - 1) / kBandRows;
  std::vector<std::vector<int>> bands(nbands);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector2d &a = pv[F(f, 0)], &b = pv[F(f, 1)], &c = pv[F(f, 2)];
    const double ymin = std::min({a.y(), b.y(), c.y()}), ymax = std::max({a.y(), b.y(), c.y()});
    if (!(ymax >= 0 && ymin < g.height_px)) continue;
    const int b0 = std::max(0, static_cast<int>(std::floor(ymin)) / kBandRows);
    const int b1 = std::min(nbands - 1, static_cast<int>(std::floor(ymax)) / kBandRows);
    for (int bi = b0; bi <= b1; ++bi) bands[bi].push_back(static_cast<int>(f));
  }
  std::vector<std::uint8_t> done(static_cast<size_t>(g.width_px) * g.height_px, 0);
  std::atomic<int> bands_done{0};
  tbb::parallel_for(0, nbands, [&](int bi) {
    const int row0 = bi * kBandRows, row1 = std::min(g.height_px, row0 + kBandRows);
    for (int f : bands[bi]) {
      const Eigen::Vector2d &a = pv[F(f, 0)], &b = pv[F(f, 1)], &c = pv[F(f, 2)];
      const double area = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
      if (std::abs(area) < 1e-12) continue;
      if (!begin(f)) continue;
      const double inv_area = 1.0 / area;
      const int x0 = std::max(0, static_cast<int>(std::floor(std::min({a.x(), b.x(), c.x()}))));
      const int x1 = std::min(g.width_px - 1, static_cast<int>(std::ceil(std::max({a.x(), b.x(), c.x()}))));
      const int y0 = std::max(row0, static_cast<int>(std::floor(std::min({a.y(), b.y(), c.y()}))));
      const int y1 = std::min(row1 - 1, static_cast<int>(std::ceil(std::max({a.y(), b.y(), c.y()}))));
      for (int y = y0; y <= y1; ++y) {
        const double py = y + 0.5;
        for (int x = x0; x <= x1; ++x) {
          const size_t idx = static_cast<size_t>(y) * g.width_px + x;
          if (done[idx]) continue;  // a pixel on a shared edge: done by the neighbour
          const double px = x + 0.5;
          const double l0 = ((b.x() - px) * (c.y() - py) - (b.y() - py) * (c.x() - px)) * inv_area;
          const double l1 = ((c.x() - px) * (a.y() - py) - (c.y() - py) * (a.x() - px)) * inv_area;
          const double l2 = 1.0 - l0 - l1;
          if (l0 < -1e-9 || l1 < -1e-9 || l2 < -1e-9) continue;
          if (pixel(f, x, y, l0, l1, l2)) done[idx] = 1;
        }
      }
    }
    band_done(++bands_done, nbands);
  });
}

}  // namespace tf::sim::detail
