// Negative and positive molds (mold.hpp): input checks and placement, the box / base plate /
// vent solids, and the booleans (mold_boolean.cpp, the CGAL translation unit).
#include "tf/sim/mold/mold.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "tf/sim/error.hpp"
#include "tf/sim/mesh/close_surface.hpp"
#include "tf/sim/mold/mold_boolean.hpp"
#include "tf/sim/mold/mold_shapes.hpp"
#include "tf/sim/mold/mold_vents.hpp"

namespace tf::sim {
namespace {

constexpr double kMm = 1e-3;
constexpr double kSnap = 1e-9;  // 1 nm: far below print resolution, far above double round-off

std::string name_of(const Mesh& m) { return m.source_path.empty() ? std::string("model") : m.source_path; }

std::string mm(double metres, int digits = 2) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << metres / kMm << " mm";
  return s.str();
}

void check_positive(double v, const char* flag, const char* what) {
  if (!(v > 0) || !std::isfinite(v)) {
    std::ostringstream m;
    m << "mold options: " << what << " (" << flag << ") must be a positive number of millimetres, got " << v;
    throw Error(m.str());
  }
}

void check_options(const MoldOptions& o) {
  check_positive(o.wall_thickness_mm, "--wall-mm", "wall thickness");
  check_positive(o.base_thickness_mm, "--base-mm", "base thickness");
  if (!(o.margin_mm >= 0) || !std::isfinite(o.margin_mm)) throw Error("mold options: the base plate margin must be >= 0 mm");
  if (o.vent_holes) {
    check_positive(o.vent_diameter_mm, "--vent-mm", "vent diameter");
    check_positive(o.vent_grid_mm, "vent_grid_mm", "vent search grid");
    if (!(o.vent_min_depth_mm >= 0)) throw Error("mold options: vent_min_depth_mm must be >= 0");
  }
  if (o.max_hole_edges < 0) throw Error("mold options: max_hole_edges must be >= 0");
}

// Area of the faces lying on z = 0 and facing down: the model's footprint on the platform,
// which becomes the pour opening of the negative mold and the joint with the base plate.
double base_area(const Mesh& m, double tol) {
  double a = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Eigen::Vector3d p0 = m.V.row(m.F(f, 0)), p1 = m.V.row(m.F(f, 1)), p2 = m.V.row(m.F(f, 2));
    if (std::abs(p0.z()) > tol || std::abs(p1.z()) > tol || std::abs(p2.z()) > tol) continue;
    const Eigen::Vector3d n = (p1 - p0).cross(p2 - p0);
    if (n.z() < 0) a += 0.5 * n.norm();
  }
  return a;
}

// Area of the model seen from above (its shadow on the platform).
double top_view_area(const Mesh& m) {
  double a = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Eigen::Vector3d p0 = m.V.row(m.F(f, 0)), p1 = m.V.row(m.F(f, 1)), p2 = m.V.row(m.F(f, 2));
    const double nz = 0.5 * (p1 - p0).cross(p2 - p0).z();
    if (nz > 0) a += nz;
  }
  return a;
}

// Repair can leave vertices no face uses (removed slivers); the booleans want every vertex
// on the surface.
Mesh without_unused_vertices(Mesh m) {
  std::vector<int> map(static_cast<size_t>(m.V.rows()), -1);
  int n = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      int& idx = map[static_cast<size_t>(m.F(f, k))];
      if (idx < 0) idx = n++;
    }
  }
  if (n == m.V.rows()) return m;
  Vertices V(n, 3);
  for (size_t i = 0; i < map.size(); ++i) {
    if (map[i] >= 0) V.row(map[i]) = m.V.row(static_cast<Eigen::Index>(i));
  }
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    for (int k = 0; k < 3; ++k) m.F(f, k) = map[static_cast<size_t>(m.F(f, k))];
  }
  m.V = std::move(V);
  return m;
}

// A boolean's result as input to the next boolean. Its new vertices are rounded to doubles,
// which can leave a zero-area sliver or two coincident points (where an input edge passes
// exactly through another's vertex, as on symmetric models); CGAL's corefinement can stall
// on such input, so remove them first.
Mesh clean_solid(const Mesh& m, const std::string& what) {
  std::vector<std::string> ignored;
  return without_unused_vertices(prepare_solid(m, what + " (intermediate solid)", SolidRepairOptions{true, 1000}, ignored));
}

// The repaired solid, checked to stand on the platform with a flat base (cut flat when asked
// or needed). `lowered` receives how far it was moved down (metres) to stand on z = 0.
Mesh placed_solid(const Mesh& model, const MoldOptions& o, MoldResult& r, const ProgressFn& progress, double& lowered) {
  lowered = 0;
  check_options(o);
  const std::string what = name_of(model);
  report(progress, "mold: checking the model", 0.0);
  // An open surface with a rim (a relief) is closed by a skirt down to the base plane: the
  // soup repair below would fill its rim like a hole, with a cap through the model.
  const Mesh* to_repair = &model;
  SurfaceClosing closing;
  if (o.repair) {
    CloseSurfaceOptions co;
    co.max_hole_edges = o.max_hole_edges;
    closing = close_open_surface(model, co);
    if (closing.kind == SurfaceKind::kRefused) throw Error(closing.message);
    if (closing.kind == SurfaceKind::kHoles || closing.kind == SurfaceKind::kRim) {
      r.repairs.push_back(closing.message);
      to_repair = &closing.mesh;
      lowered -= closing.lifted_m;  // raised onto the platform by the plinth
    }
  }
  Mesh solid = without_unused_vertices(prepare_solid(*to_repair, what, SolidRepairOptions{o.repair, o.max_hole_edges}, r.repairs));
  report(progress, "mold: checking the model", 1.0);
  const Bounds b = bounds(solid.V);
  const double tol = 1e-6;  // 1 µm: float round-off of a file in millimetres
  if (b.min.z() < -tol) {
    throw Error(what + ": the model reaches " + mm(-b.min.z()) +
                " below the platform (z < 0); place it with its base on z = 0 (thermoform places models that way)");
  }
  if (b.min.z() > tol) {
    r.warnings.push_back("the model floated " + mm(b.min.z(), 3) + " above the platform; moved down to z = 0");
    solid.V.col(2).array() -= b.min.z();
    lowered += b.min.z();
  }
  // Base vertices within round-off of the platform go onto it exactly (see the cut below).
  for (Eigen::Index i = 0; i < solid.V.rows(); ++i) {
    if (std::abs(solid.V(i, 2)) <= kSnap) solid.V(i, 2) = 0.0;
  }
  double base = base_area(solid, tol);
  const double height = b.max.z() - b.min.z();
  double cut = o.base_cut_mm > 0 ? o.base_cut_mm * kMm : 0.0;
  if (o.base_cut_mm < 0 && base <= 0) cut = std::max(0.5 * kMm, 0.02 * height);
  if (cut > 0) {
    if (cut >= height) {
      throw Error(what + ": the base cut (" + mm(cut) + ") is not below the model's top (" + mm(height) +
                  "); choose a smaller cut");
    }
    const Bounds sb = bounds(solid.V);
    const Mesh below = make_box(Eigen::Vector3d(sb.min.x() - 1 * kMm, sb.min.y() - 1 * kMm, -1 * kMm),
                                Eigen::Vector3d(sb.max.x() + 1 * kMm, sb.max.y() + 1 * kMm, cut));
    solid = solid_difference(solid, below, progress, "mold: cutting the base flat");
    // The cut's new vertices were computed in doubles and sit within round-off of the plane:
    // put them on it exactly, or the next boolean meets a base that is almost but not quite
    // coplanar with the box's floor (CGAL's corefinement crawls through such near-degenerate
    // configurations). Then check the result as a solid again (clean_solid), snapped as it is.
    for (Eigen::Index i = 0; i < solid.V.rows(); ++i) {
      if (std::abs(solid.V(i, 2) - cut) <= kSnap) solid.V(i, 2) = cut;
    }
    solid = clean_solid(solid, what);
    solid.V.col(2).array() -= cut;
    lowered += cut;
    r.warnings.push_back("cut the model flat " + mm(cut) + " above its lowest point (the slice below is not in the mold) "
                         "so that it stands on the platform; choose the height with the base cut option (--cut-base-mm)");
    base = base_area(solid, tol);
  }
  if (base <= 0) {
    throw Error(what + ": no face of the model lies flat on the platform (z = 0), so the mold would have no opening "
                       "to pour gypsum into and no joint with the base plate; cut the model flat at its base "
                       "(--cut-base-mm N)");
  }
  const double shadow = top_view_area(solid);
  if (base < 0.1 * shadow) {
    std::ostringstream m;
    m << "the model's flat base (" << base / (kMm * kMm) << " mm²) is under 10 % of its top-view area ("
      << shadow / (kMm * kMm) << " mm²): the pour opening is small and the cast will rest on little";
    r.warnings.push_back(m.str());
  }
  return solid;
}

Eigen::Matrix4d lowering(double dz) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T(2, 3) = -dz;
  return T;
}

std::string volume_text(double m3) {
  std::ostringstream s;
  s.precision(6);
  s << m3 * 1e6 << " cm³";
  return s.str();
}

// The mold as built, through the test hook (if any) and the check; returns it.
Mesh checked(Mesh mold, double expected_m3, const MoldOptions& o, const std::string& which, const std::string& what,
             const ProgressFn& progress) {
  if (o.tamper_before_check) o.tamper_before_check(mold);
  report(progress, "mold: checking the " + which + " mold", 0.0);
  // Corefinement decides exactly but rounds its new points to doubles: where an edge of one
  // operand meets an edge of the other (a vent's 24-gon against a 48-sided pit floor), the
  // rounded result can cross itself by round-off. That alone is resolved by autorefinement
  // (clean_solid) once; anything else (open, inside out, wrong volume) is refused as built.
  const std::vector<std::string> problems = solid_problems(mold);
  if (problems.size() == 1 && problems.front() == "self-intersecting") mold = clean_solid(mold, what);
  check_mold(mold, expected_m3, which, what);
  report(progress, "mold: checking the " + which + " mold", 1.0);
  return mold;
}

double box_volume(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  const Eigen::Vector3d d = hi - lo;
  return d.x() * d.y() * d.z();
}

}  // namespace

void check_mold(const Mesh& mold, double expected_m3, const std::string& which, const std::string& what,
                double rel_tol) {
  std::vector<std::string> problems = mold.F.rows() == 0 ? std::vector<std::string>{"it has no faces"} : solid_problems(mold);
  const double v = mold.F.rows() == 0 ? 0.0 : enclosed_volume(mold);
  if (problems.empty() && v <= 0) problems.push_back("it is inside out (its volume is " + volume_text(v) + ")");
  if (problems.empty() && std::abs(v - expected_m3) > rel_tol * std::abs(expected_m3)) {
    std::ostringstream m;
    m << "its volume is " << volume_text(v) << " where " << volume_text(expected_m3) << " were expected ("
      << 100.0 * (v - expected_m3) / expected_m3 << " %)";
    problems.push_back(m.str());
  }
  if (problems.empty()) return;
  std::string list;
  for (const std::string& p : problems) list += (list.empty() ? "" : "; ") + p;
  throw Error(what + ": the " + which + " mold failed its check (" + list +
              "), so it was not written. The boolean of the mold box and the model went wrong on this model: "
              "try another --wall-mm, --base-mm or --cut-base-mm, or remesh the model (uniform triangles, "
              "no slivers) in a modeller; please report the model");
}

double enclosed_volume(const Mesh& mesh) {
  double v = 0;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const Eigen::Vector3d p0 = mesh.V.row(mesh.F(f, 0)), p1 = mesh.V.row(mesh.F(f, 1)), p2 = mesh.V.row(mesh.F(f, 2));
    v += p0.dot(p1.cross(p2));
  }
  return v / 6.0;
}

MoldResult make_negative_mold(const Mesh& model, const MoldOptions& o, const ProgressFn& progress) {
  MoldResult r;
  double lowered = 0;
  const Mesh solid = placed_solid(model, o, r, progress, lowered);
  const Bounds b = bounds(solid.V);
  const double wall = o.wall_thickness_mm * kMm;
  const double top = b.max.z() + o.base_thickness_mm * kMm;
  // The box's floor is the platform plane: the model's base faces lie in it, so the
  // difference leaves the cavity open there.
  const Eigen::Vector3d box_lo(b.min.x() - wall, b.min.y() - wall, 0.0), box_hi(b.max.x() + wall, b.max.y() + wall, top);
  const Mesh box = make_box(box_lo, box_hi);
  Mesh mold = checked(solid_difference(box, solid, progress, "mold: box minus model"),
                      box_volume(box_lo, box_hi) - enclosed_volume(solid), o, "negative", name_of(model), progress);
  if (o.flip_negative_for_printing) {
    // Rotate 180° about x and lift: the pour opening faces up, the closed end is the print bed.
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T(1, 1) = -1;
    T(2, 2) = -1;
    T(2, 3) = top;
    r.model_to_mold = T;
    mold = transformed(mold, T);
  }
  r.model_to_mold = r.model_to_mold * lowering(lowered);
  if (o.wall_thickness_mm < 1.2) {
    r.warnings.push_back("walls under 1.2 mm (3 perimeters of a 0.4 mm nozzle) may leak or bulge under the gypsum");
  }
  if (o.vent_holes) {
    r.warnings.push_back("vents are made in the positive mold only; drill them into the gypsum cast at its low points "
                         "(see `thermoform mold --positive`)");
  }
  r.volume_m3 = enclosed_volume(mold);
  r.mesh = std::move(mold);
  return r;
}

MoldResult make_positive_mold(const Mesh& model, const MoldOptions& o, const ProgressFn& progress) {
  MoldResult r;
  double lowered = 0;
  const Mesh solid = placed_solid(model, o, r, progress, lowered);
  const Bounds b = bounds(solid.V);
  const double margin = o.margin_mm * kMm;
  const double base = o.base_thickness_mm * kMm;
  // The plate's top is the platform plane, where the model's base lies: the union fuses them.
  const Eigen::Vector3d plate_lo(b.min.x() - margin, b.min.y() - margin, -base), plate_hi(b.max.x() + margin, b.max.y() + margin, 0.0);
  const Mesh plate = make_box(plate_lo, plate_hi);
  Mesh mold = solid_union(solid, plate, progress, "mold: model plus base plate");
  double expected = enclosed_volume(solid) + box_volume(plate_lo, plate_hi);
  if (o.vent_holes) mold = clean_solid(mold, name_of(model));  // it goes into another boolean
  if (o.vent_holes) {
    report(progress, "mold: finding vent sites", 0.0);
    const double radius = 0.5 * o.vent_diameter_mm * kMm;
    const std::vector<VentSite> sites =
        find_vent_sites(solid, radius, o.vent_min_depth_mm * kMm, o.vent_grid_mm * kMm, base, r.warnings);
    report(progress, "mold: finding vent sites", 1.0);
    if (!sites.empty()) {
      std::vector<Mesh> cylinders;
      // 24 sides: within 1 % of the circle's outline, and equal in area to the circle.
      for (const VentSite& s : sites) {
        cylinders.push_back(make_cylinder(s.hole.low_point.x(), s.hole.low_point.y(), radius, -base - 1e-3,
                                          s.channel_top_z, 24, true));
        r.vents.push_back(s.hole);
      }
      mold = solid_difference(mold, concatenate(cylinders), progress, "mold: drilling vents");
      // Each 24-sided channel has the circle's area and removes it along its drilled length.
      for (const VentHole& v : r.vents) expected -= M_PI * radius * radius * v.length;
    }
  }
  mold = checked(std::move(mold), expected, o, "positive", name_of(model), progress);
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T(2, 3) = base;  // the plate's underside on the print bed / the platform
  r.model_to_mold = T * lowering(lowered);
  mold = transformed(mold, T);
  for (VentHole& v : r.vents) v.low_point.z() += lowered;  // back in the caller's model coordinates
  r.volume_m3 = enclosed_volume(mold);
  r.mesh = std::move(mold);
  return r;
}

}  // namespace tf::sim
