#pragma once
// Where a positive mold needs vent holes: the pits of the surface seen from above, i.e. the
// regions the sheet closes over before the air beneath it can reach the platform's vacuum.
// Found on a height field (Embree rays straight down) by priority flood (Barnes et al.
// 2014): a cell's spill level is the lowest rim over which water poured there would reach
// the edge of the field; cells below their spill level are in a pit, and each pit deeper
// than the threshold gets one vent at its lowest cell.
#include <string>
#include <vector>

#include "tf/sim/mesh/mesh.hpp"
#include "tf/sim/mold/mold.hpp"

namespace tf::sim {

// Top surface z (metres) on a regular grid of cell centres x0 + (i + 0.5) cell, y0 + (j + 0.5)
// cell; cells the model does not cover read 0 (the platform or the base plate).
struct HeightField {
  double x0 = 0, y0 = 0, cell = 0;
  int nx = 0, ny = 0;
  std::vector<double> z;       // nx * ny, row-major in j
  std::vector<char> covered;   // 1 where a ray hit the model
  double at(int i, int j) const { return z[static_cast<size_t>(j) * nx + i]; }
};

// The grid covers the model's footprint plus two cells on each side; `cell` is enlarged when
// more than max_cells_per_side cells would be needed.
HeightField top_height_field(const Mesh& model, double cell, int max_cells_per_side = 1024);

// Spill level per cell (same layout as z): at least z, the edge cells equal to z.
std::vector<double> spill_levels(const HeightField& hf);

struct VentSite {
  VentHole hole;             // low point, pit depth, length drilled through the mold
  double channel_top_z = 0;  // top of the subtracted cylinder (just above the pit floor)
};

// One site per pit at least min_depth deep; sites closer than two vent diameters to a deeper
// one are dropped (with a warning appended). Lengths measured down to z = -base_thickness.
std::vector<VentSite> find_vent_sites(const Mesh& model, double vent_radius, double min_depth, double cell,
                                      double base_thickness, std::vector<std::string>& warnings);

}  // namespace tf::sim
