#include "tf/sim/forming/forming_placement.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <sstream>
#include <string>

#include "tf/sim/error.hpp"

namespace tf::sim {

MoldPlacement place_mold_for_forming(const Mesh& mold, const Params& params) {
  validate(params, "params");
  const std::string name = mold.source_path.empty() ? "mold" : mold.source_path;
  if (mold.num_vertices() == 0 || mold.num_faces() == 0)
    throw Error(name + ": the mold has no triangles; give a mesh with at least one face");
  if (!mold.V.allFinite())
    throw Error(name + ": the mold has non-finite (NaN or infinite) vertex coordinates; repair the file");
  const Bounds b = bounds(mold.V);
  const double diag = b.size().norm();
  long degenerate = 0;
  int first = -1;
  for (int f = 0; f < mold.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k)
      if (mold.F(f, k) < 0 || mold.F(f, k) >= mold.num_vertices())
        throw Error(name + ": face " + std::to_string(f) + " references missing vertex " +
                    std::to_string(mold.F(f, k)) + "; repair the file");
    const Eigen::Vector3d a = mold.V.row(mold.F(f, 0)), c1 = mold.V.row(mold.F(f, 1)), c2 = mold.V.row(mold.F(f, 2));
    if ((c1 - a).cross(c2 - a).norm() <= 1e-12 * diag * diag) {
      if (first < 0) first = f;
      ++degenerate;
    }
  }
  if (degenerate > 0)
    throw Error(name + ": " + std::to_string(degenerate) + " degenerate (zero-area) faces, e.g. face " +
                std::to_string(first) + "; remove or repair them (e.g. merge duplicate vertices in a mesh editor)");
  MoldPlacement pl;
  pl.size = b.size();
  pl.translation = Eigen::Vector3d(-(b.min.x() + b.max.x()) / 2, -(b.min.y() + b.max.y()) / 2, -b.min.z());
  pl.V = mold.V.rowwise() + pl.translation.transpose();
  const double free_x = params.sheet_width_mm - 2 * params.clamp_overlap_mm;
  const double free_y = params.sheet_length_mm - 2 * params.clamp_overlap_mm;
  std::ostringstream m;
  m.precision(4);
  if (pl.size.x() * 1e3 >= free_x || pl.size.y() * 1e3 >= free_y) {
    m << name << ": the mold is " << pl.size.x() * 1e3 << " x " << pl.size.y() * 1e3
      << " mm but the forming area inside the clamp frame is " << free_x << " x " << free_y
      << " mm; scale the mold down or use a larger sheet (sheet_width_mm, sheet_length_mm, clamp_overlap_mm)";
    throw Error(m.str());
  }
  if (pl.size.z() * 1e3 >= params.chamber_depth_mm) {
    m << name << ": the mold is " << pl.size.z() * 1e3 << " mm tall but the chamber is "
      << params.chamber_depth_mm << " mm deep (chamber_depth_mm): it would touch the sheet before the "
      << "raise; use a lower mold or a deeper chamber";
    throw Error(m.str());
  }
  if (platform_lift_m(params) < 0) {
    m << "params: mold_final_height_mm = " << params.mold_final_height_mm
      << " puts the mold below the lowered platform; give a value >= -chamber_depth_mm (" << -params.chamber_depth_mm << ")";
    throw Error(m.str());
  }
  return pl;
}

}  // namespace tf::sim
