#include "tf/sim/mesh/placement.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <sstream>

#include "tf/sim/error.hpp"

namespace tf::sim {

Eigen::Matrix3d up_axis_rotation(const std::string& up) {
  using Eigen::AngleAxisd;
  using Eigen::Vector3d;
  const double h = M_PI / 2;
  if (up == "z" || up == "+z") return Eigen::Matrix3d::Identity();
  if (up == "y" || up == "+y") return AngleAxisd(h, Vector3d::UnitX()).toRotationMatrix();   // +y -> +z
  if (up == "-y") return AngleAxisd(-h, Vector3d::UnitX()).toRotationMatrix();              // -y -> +z
  if (up == "x" || up == "+x") return AngleAxisd(-h, Vector3d::UnitY()).toRotationMatrix();  // +x -> +z
  if (up == "-x") return AngleAxisd(h, Vector3d::UnitY()).toRotationMatrix();               // -x -> +z
  if (up == "-z") return AngleAxisd(M_PI, Vector3d::UnitX()).toRotationMatrix();            // -z -> +z
  throw Error("up axis '" + up + "' is not one of x, y, z, -x, -y, -z");
}

Placement place_on_platform(Mesh& mesh, const PlacementOptions& options) {
  const std::string file = mesh.source_path.empty() ? "<mesh>" : mesh.source_path;
  if (mesh.V.rows() == 0) throw Error(file + ": cannot place an empty model on the platform");
  if (!mesh.V.allFinite()) throw Error(file + ": cannot place a model with NaN or infinite vertices; fix the model first");
  Placement p;
  p.before = bounds(mesh.V);
  p.rotation = up_axis_rotation(options.up);
  Vertices R = mesh.V * p.rotation.transpose();
  const Bounds rb = bounds(R);
  if (options.fit_m) {
    const double target = *options.fit_m;
    if (!(target > 0) || !std::isfinite(target))
      throw Error("fit size must be a positive number of millimetres, got " + std::to_string(target * 1e3));
    const Eigen::Vector3d s = rb.size();
    double extent = 0;
    switch (options.fit_axis) {
      case 'h': extent = std::max(s.x(), s.y()); break;
      case 'x': extent = s.x(); break;
      case 'y': extent = s.y(); break;
      case 'z': extent = s.z(); break;
      default: throw Error(std::string("fit axis '") + options.fit_axis + "' is not one of h, x, y, z");
    }
    if (!(extent > 0)) throw Error(file + ": the model has zero extent along the fit axis; it cannot be scaled to a size");
    p.scale = target / extent;
  }
  // Centre x, y on the sheet and put the lowest point on the platform, after scaling.
  const Eigen::Vector3d lo = p.scale * rb.min, hi = p.scale * rb.max;
  p.translation = Eigen::Vector3d(-0.5 * (lo.x() + hi.x()), -0.5 * (lo.y() + hi.y()), -lo.z());
  mesh.V = (p.scale * R).rowwise() + p.translation.transpose();
  p.after = bounds(mesh.V);
  return p;
}

SheetFit check_sheet_fit(const Bounds& placed, const Params& params) {
  SheetFit f;
  const double overlap = 2e-3 * params.clamp_overlap_mm;
  f.usable_x_m = params.sheet_width_mm * 1e-3 - overlap;
  f.usable_y_m = params.sheet_length_mm * 1e-3 - overlap;
  const Eigen::Vector3d s = placed.size();
  f.model_x_m = s.x();
  f.model_y_m = s.y();
  f.model_z_m = s.z();
  f.over_x_m = std::max(0.0, s.x() - f.usable_x_m);
  f.over_y_m = std::max(0.0, s.y() - f.usable_y_m);
  f.over_z_m = std::max(0.0, s.z() - params.chamber_depth_mm * 1e-3);
  const double horizontal = std::max(s.x(), s.y());
  // The largest-horizontal-extent target at which both x and y fit (and the height too).
  double factor = std::min(s.x() > 0 ? f.usable_x_m / s.x() : INFINITY, s.y() > 0 ? f.usable_y_m / s.y() : INFINITY);
  if (s.z() > 0) factor = std::min(factor, params.chamber_depth_mm * 1e-3 / s.z());
  f.largest_fitting_horizontal_m = horizontal * factor;
  f.fits = f.over_x_m == 0 && f.over_y_m == 0 && f.over_z_m == 0;
  if (!f.fits) {
    std::ostringstream m;
    m.precision(4);
    m << "the placed model (" << s.x() * 1e3 << " x " << s.y() * 1e3 << " x " << s.z() * 1e3
      << " mm) does not fit the forming area of the sheet (" << f.usable_x_m * 1e3 << " x " << f.usable_y_m * 1e3
      << " mm: " << params.sheet_width_mm << " x " << params.sheet_length_mm << " mm minus " << params.clamp_overlap_mm
      << " mm clamp overlap per side; chamber depth " << params.chamber_depth_mm << " mm):";
    if (f.over_x_m > 0) m << " " << f.over_x_m * 1e3 << " mm too wide (x);";
    if (f.over_y_m > 0) m << " " << f.over_y_m * 1e3 << " mm too long (y);";
    if (f.over_z_m > 0) m << " " << f.over_z_m * 1e3 << " mm too tall (z);";
    m << " --fit-mm " << std::floor(f.largest_fitting_horizontal_m * 1e4 + 1e-6) / 10 << " or less would fit";
    f.message = m.str();
  }
  return f;
}

}  // namespace tf::sim
