// Vent sites of a positive mold: height field from above, priority flood, one vent per pit.
#include "tf/sim/mold/mold_vents.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <sstream>

#include "tf/sim/error.hpp"
#include "tf/sim/mold/mold_raycast.hpp"

namespace tf::sim {

HeightField top_height_field(const Mesh& model, double cell, int max_cells_per_side) {
  if (!(cell > 0)) throw Error("vent search: the grid cell must be positive");
  const Bounds b = bounds(model.V);
  HeightField hf;
  const double ex = b.max.x() - b.min.x();
  const double ey = b.max.y() - b.min.y();
  hf.cell = std::max(cell, std::max(ex, ey) / std::max(1, max_cells_per_side - 4));
  hf.nx = static_cast<int>(std::ceil(ex / hf.cell)) + 4;
  hf.ny = static_cast<int>(std::ceil(ey / hf.cell)) + 4;
  hf.x0 = b.min.x() - 2 * hf.cell;
  hf.y0 = b.min.y() - 2 * hf.cell;
  const double z_start = b.max.z() + 1e-3;
  std::vector<Eigen::Vector3d> origins;
  origins.reserve(static_cast<size_t>(hf.nx) * hf.ny);
  for (int j = 0; j < hf.ny; ++j) {
    for (int i = 0; i < hf.nx; ++i) {
      origins.emplace_back(hf.x0 + (i + 0.5) * hf.cell, hf.y0 + (j + 0.5) * hf.cell, z_start);
    }
  }
  MoldRaycaster rc(model);
  const std::vector<double> t = rc.first_hits(origins, Eigen::Vector3d(0, 0, -1), 0.0);
  hf.z.resize(t.size());
  hf.covered.resize(t.size());
  for (size_t k = 0; k < t.size(); ++k) {
    hf.covered[k] = std::isfinite(t[k]) ? 1 : 0;
    hf.z[k] = hf.covered[k] ? std::max(0.0, z_start - t[k]) : 0.0;
  }
  return hf;
}

std::vector<double> spill_levels(const HeightField& hf) {
  const size_t n = hf.z.size();
  std::vector<double> level(n, 0.0);
  std::vector<char> done(n, 0);
  using Item = std::pair<double, size_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  for (int j = 0; j < hf.ny; ++j) {
    for (int i = 0; i < hf.nx; ++i) {
      if (i == 0 || j == 0 || i == hf.nx - 1 || j == hf.ny - 1) {
        const size_t k = static_cast<size_t>(j) * hf.nx + i;
        level[k] = hf.z[k];
        done[k] = 1;
        open.emplace(level[k], k);
      }
    }
  }
  while (!open.empty()) {
    const auto [lv, k] = open.top();
    open.pop();
    const int i = static_cast<int>(k % hf.nx);
    const int j = static_cast<int>(k / hf.nx);
    for (int dj = -1; dj <= 1; ++dj) {
      for (int di = -1; di <= 1; ++di) {
        const int a = i + di, c = j + dj;
        if ((di == 0 && dj == 0) || a < 0 || c < 0 || a >= hf.nx || c >= hf.ny) continue;
        const size_t q = static_cast<size_t>(c) * hf.nx + a;
        if (done[q]) continue;
        done[q] = 1;
        level[q] = std::max(hf.z[q], lv);
        open.emplace(level[q], q);
      }
    }
  }
  return level;
}

std::vector<VentSite> find_vent_sites(const Mesh& model, double vent_radius, double min_depth, double cell,
                                      double base_thickness, std::vector<std::string>& warnings) {
  const HeightField hf = top_height_field(model, cell);
  const std::vector<double> level = spill_levels(hf);
  const size_t n = hf.z.size();
  // Cells under water by more than a rounding margin form pits (8-connected components).
  const double wet = 1e-6;
  std::vector<int> comp(n, -1);
  std::vector<VentSite> sites;
  for (size_t s = 0; s < n; ++s) {
    if (comp[s] >= 0 || level[s] - hf.z[s] <= wet) continue;
    const int id = static_cast<int>(sites.size());
    std::vector<size_t> stack{s};
    std::vector<size_t> cells;
    comp[s] = id;
    size_t lowest = s;
    while (!stack.empty()) {
      const size_t k = stack.back();
      stack.pop_back();
      cells.push_back(k);
      if (hf.z[k] < hf.z[lowest]) lowest = k;
      const int i = static_cast<int>(k % hf.nx), j = static_cast<int>(k / hf.nx);
      for (int dj = -1; dj <= 1; ++dj) {
        for (int di = -1; di <= 1; ++di) {
          const int a = i + di, c = j + dj;
          if (a < 0 || c < 0 || a >= hf.nx || c >= hf.ny) continue;
          const size_t q = static_cast<size_t>(c) * hf.nx + a;
          if (comp[q] >= 0 || level[q] - hf.z[q] <= wet) continue;
          comp[q] = id;
          stack.push_back(q);
        }
      }
    }
    // A flat pit floor has many lowest cells: take the one nearest their centroid, so that the
    // vent sits in the middle of the floor and not against a wall.
    {
      const double floor_tol = std::max(1e-6, 0.02 * (level[lowest] - hf.z[lowest]));
      Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
      std::vector<size_t> floor;
      for (size_t k : cells) {
        if (hf.z[k] <= hf.z[lowest] + floor_tol) {
          floor.push_back(k);
          centroid += Eigen::Vector2d(static_cast<double>(k % hf.nx), static_cast<double>(k / hf.nx));
        }
      }
      centroid /= static_cast<double>(floor.size());
      double best = std::numeric_limits<double>::infinity();
      for (size_t k : floor) {
        const double d = (Eigen::Vector2d(static_cast<double>(k % hf.nx), static_cast<double>(k / hf.nx)) - centroid).squaredNorm();
        if (d < best) {
          best = d;
          lowest = k;
        }
      }
    }
    VentSite site;
    const int li = static_cast<int>(lowest % hf.nx), lj = static_cast<int>(lowest / hf.nx);
    site.hole.low_point = Eigen::Vector3d(hf.x0 + (li + 0.5) * hf.cell, hf.y0 + (lj + 0.5) * hf.cell, hf.z[lowest]);
    site.hole.pit_depth = level[lowest] - hf.z[lowest];
    site.hole.length = hf.z[lowest] + base_thickness;
    // The channel must break through the floor everywhere inside its radius, and stay below
    // the spill level so that it does not cut the pit's rim.
    const int reach = static_cast<int>(std::ceil(vent_radius / hf.cell)) + 1;
    double floor_max = hf.z[lowest];
    for (int dj = -reach; dj <= reach; ++dj) {
      for (int di = -reach; di <= reach; ++di) {
        const int a = li + di, c = lj + dj;
        if (a < 0 || c < 0 || a >= hf.nx || c >= hf.ny) continue;
        floor_max = std::max(floor_max, hf.at(a, c));
      }
    }
    site.channel_top_z = std::min(floor_max + 1e-4, hf.z[lowest] + 0.5 * site.hole.pit_depth);
    site.channel_top_z = std::max(site.channel_top_z, hf.z[lowest] + 1e-5);
    sites.push_back(site);
  }
  // Deepest pits first; keep those deep enough and not crowding a deeper vent.
  std::sort(sites.begin(), sites.end(), [](const VentSite& a, const VentSite& b) { return a.hole.pit_depth > b.hole.pit_depth; });
  std::vector<VentSite> kept;
  int shallow = 0, crowded = 0;
  for (const VentSite& s : sites) {
    if (s.hole.pit_depth < min_depth) {
      ++shallow;
      continue;
    }
    bool near = false;
    for (const VentSite& k : kept) {
      if ((k.hole.low_point.head<2>() - s.hole.low_point.head<2>()).norm() < 4.0 * vent_radius) near = true;
    }
    if (near) {
      ++crowded;
      continue;
    }
    kept.push_back(s);
  }
  if (crowded > 0) {
    std::ostringstream m;
    m << crowded << " pit(s) lie within two vent diameters of a deeper vent and share it";
    warnings.push_back(m.str());
  }
  (void)shallow;
  return kept;
}

}  // namespace tf::sim
