// prepare_placement.hpp: the placement's transform both ways, and invert on a formed sheet
// given in the model file's coordinates.
#include "tf/host/prepare_placement.hpp"

#include <cmath>
#include <sstream>
#include <utility>

#include "tf/sim/error.hpp"
#include "tf/sim/mesh/mesh_io.hpp"

namespace tf::host {

sim::Vertices to_platform(const sim::Placement& p, const sim::Vertices& model_file) {
  return ((p.scale * model_file) * p.rotation.transpose()).rowwise() + p.translation.transpose();
}

sim::Vertices to_model_file(const sim::Placement& p, const sim::Vertices& platform) {
  // Row vectors: x^T = (x'^T - t^T) R / s, R a rotation (R^-1 = R^T).
  return ((platform.rowwise() - p.translation.transpose()) * p.rotation) / p.scale;
}

namespace {

// The sheet's rim is clamped: its corners keep their flat positions, in a horizontal plane.
// On the platform the formed corners' diagonals must therefore have their flat lengths and
// lie level; a FORMED.obj from prepare read without prepare's --up / --fit-mm is off by the
// placement's scale or rotation, and the print would be garbage.
void check_sheet_lines_up(const sim::SheetCorrespondence& sheet, const std::string& formed_path) {
  const auto& flat = sheet.flat_mm;
  Eigen::Index corner[4] = {0, 0, 0, 0};  // extreme x + y, x - y, -x + y, -x - y
  for (Eigen::Index i = 0; i < flat.rows(); ++i) {
    const double a[4] = {flat(i, 0) + flat(i, 1), flat(i, 0) - flat(i, 1), -flat(i, 0) + flat(i, 1), -flat(i, 0) - flat(i, 1)};
    for (int k = 0; k < 4; ++k) {
      const double b[4] = {flat(corner[k], 0) + flat(corner[k], 1), flat(corner[k], 0) - flat(corner[k], 1),
                           -flat(corner[k], 0) + flat(corner[k], 1), -flat(corner[k], 0) - flat(corner[k], 1)};
      if (a[k] > b[k]) corner[k] = i;
    }
  }
  for (const auto& [i, j] : {std::pair{0, 3}, std::pair{1, 2}}) {
    const double flat_mm = (flat.row(corner[i]) - flat.row(corner[j])).norm();
    const Eigen::Vector3d d = (sheet.formed_m.row(corner[i]) - sheet.formed_m.row(corner[j])).transpose() * 1e3;
    if (!(flat_mm > 0)) continue;
    const double ratio = d.norm() / flat_mm;
    if (std::abs(ratio - 1) > 0.01 || std::abs(d.z()) > 0.01 * flat_mm) {
      std::ostringstream m;
      m.precision(4);
      m << formed_path << ": the sheet's clamped corners are " << ratio << " times their flat distance apart"
        << (std::abs(d.z()) > 0.01 * flat_mm ? " and not level" : "")
        << " once the model is placed: the formed sheet does not line up with the model. A formed.obj from "
           "`thermoform prepare` is in the model file's coordinates: pass the --up and --fit-mm that prepare was given";
      throw sim::Error(m.str());
    }
  }
}

}  // namespace

LaidOutPrint invert_formed_file(const std::string& formed_path, const std::string& model_path,
                                const sim::PlacementOptions& placement, const sim::Params& params,
                                const PrintLayoutOptions& options, const sim::ProgressFn& progress) {
  sim::LoadOptions lo;
  lo.load_textures = false;
  const sim::Mesh formed = sim::load_model(formed_path, lo);
  sim::SheetCorrespondence sheet = sim::correspondence_from_formed_mesh(formed);
  sim::Mesh model = sim::load_model(model_path);
  const sim::Placement p = sim::place_on_platform(model, placement);
  sheet.formed_m = to_platform(p, sheet.formed_m);
  check_sheet_lines_up(sheet, formed_path);
  return lay_out_print(sheet, model, params, options, progress);
}

}  // namespace tf::host
