#pragma once
// Molds for thermoforming (paper §3.1, §3.4 step 3) and the undercut report.
//
// Coordinates: the model as placed on the platform (z up, its base at z = 0, metres). Option
// lengths are in millimetres because they come straight from flags and JSON.
//
// - Negative mold (PLA print, filled with gypsum, PLA melted off): a box around the model
//   minus the model (CGAL corefinement). The cavity opens at the model's base plane z = 0,
//   which is where the gypsum is poured. The result is turned over (rotated 180° about x)
//   so that the opening faces up and the mold's closed top sits on the print bed:
//   MoldResult::model_to_mold says how model points map into the mold's coordinates.
// - Positive mold (printed directly in a heat-resistant material): the model united with a
//   base plate under its footprint, closed; optional vent holes from the concave low points
//   (where the sheet would trap air) down through the plate.
// - Models that are not closed or self-intersect are repaired (CGAL PMP) or refused with a
//   tf::sim::Error naming the defect and what to do.
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "tf/sim/mesh/mesh.hpp"
#include "tf/sim/progress.hpp"

namespace tf::sim {

struct MoldOptions {
  // Negative mold: PLA wall between the cavity and the outside of the box, on the four sides.
  double wall_thickness_mm = 3.0;
  // Negative mold: solid floor between the model's highest point and the box's closed end.
  // Positive mold: thickness of the base plate under the model.
  double base_thickness_mm = 3.0;
  // Positive mold: how far the base plate reaches beyond the model's footprint on each side.
  double margin_mm = 5.0;
  // Positive mold only: drill vent channels from the concave low points down through the plate.
  bool vent_holes = false;
  double vent_diameter_mm = 1.0;
  // A pit shallower than this (its depth below the rim where air can escape) gets no vent.
  double vent_min_depth_mm = 0.5;
  // Resolution of the height field seen from above that the low points are searched on.
  double vent_grid_mm = 0.5;
  // Negative mold: turn it over so that the pour opening faces up (print orientation).
  bool flip_negative_for_printing = true;
  // Models need a flat base on the platform (the pour opening, the joint with the plate).
  // < 0: automatic: only a model without one (a duck touching the platform at its belly) is
  // cut flat, 2 % of its height above its lowest point (at least 0.5 mm); 0: never cut
  // (refuse such a model); > 0: always cut this much. The slice below the cut is removed and
  // the rest lowered onto z = 0 (model_to_mold includes that shift) with a warning.
  double base_cut_mm = -1;
  // Repair open / degenerate / self-intersecting models (true) or refuse them (false).
  bool repair = true;
  // Holes with at most this many border edges are filled during repair; larger ones refuse.
  // An open surface with one rim (a relief, close_surface.hpp) is closed by a skirt instead.
  int max_hole_edges = 200;
  // Fault injection for tests: called with each mold as built, before it is checked (the check
  // must then refuse it). Empty in real use.
  std::function<void(Mesh&)> tamper_before_check;
};

// A vent channel: a vertical cylinder through the positive mold.
struct VentHole {
  Eigen::Vector3d low_point;  // the pit's lowest surface point (model coordinates, metres)
  double pit_depth = 0;       // metres below the pit's spill level
  double length = 0;          // metres of solid drilled (from the low point through the plate)
};

struct MoldResult {
  Mesh mesh;                     // closed triangle mesh, metres, in print orientation
  Eigen::Matrix4d model_to_mold = Eigen::Matrix4d::Identity();  // homogeneous, metres
  double volume_m3 = 0;          // enclosed volume of `mesh`
  std::vector<VentHole> vents;   // positive mold with vent_holes only
  std::vector<std::string> repairs;   // what repair changed on the input model
  std::vector<std::string> warnings;  // things the user should know (thin walls, no flat base, ...)
};

// Both throw tf::sim::Error for models that cannot be molded (empty, open beyond repair,
// self-intersecting with repair off, below the platform) and for invalid options. Every mold
// is checked before it is returned (check_mold): closed, outward oriented, free of
// self-intersections, and its volume within 0.1 % of box minus model (negative) or model plus
// plate minus vents (positive); one that fails throws, naming what failed and what to do.
MoldResult make_negative_mold(const Mesh& model, const MoldOptions& options = {}, const ProgressFn& progress = {});
MoldResult make_positive_mold(const Mesh& model, const MoldOptions& options = {}, const ProgressFn& progress = {});

// What the sheet, coming down from above, cannot reach or would lock on.
enum class SurfaceClass : std::uint8_t {
  reachable = 0,    // faces up or sideways and nothing of the model is above it
  base = 1,         // lies on the platform (z = 0, facing down): no sheet there, no undercut
  facing_down = 2,  // normal points down: an overhang's underside; a sheet pulled under it locks
  occluded = 3,     // faces up or sideways but the model is above it (under an overhang)
};

struct UndercutOptions {
  // Faces within this angle of vertical count as walls (neither up nor down).
  double wall_tolerance_deg = 0.5;
  // Walls reachable from above with less draft than this are listed as zero_draft (they grip
  // the formed part; demolding needs force). Not counted as undercuts.
  double min_draft_deg = 1.0;
  // Faces whose every vertex is within this height of z = 0 and that face down are the base.
  double base_tolerance_mm = 1e-3;
};

struct UndercutReport {
  double undercut_area_mm2 = 0;   // facing_down + occluded
  int undercut_faces = 0;
  double facing_down_area_mm2 = 0;
  double occluded_area_mm2 = 0;
  double zero_draft_area_mm2 = 0; // reachable walls steeper than min_draft_deg
  double reachable_area_mm2 = 0;
  double base_area_mm2 = 0;
  std::vector<int> faces;                  // indices of the undercut faces
  std::vector<int> zero_draft_faces;       // indices of the reachable walls without draft
  std::vector<SurfaceClass> face_class;    // one per model face
};

// The model in its platform placement (base at z = 0). Rays straight up from every face
// centroid (Embree) decide occlusion.
UndercutReport find_undercuts(const Mesh& model, const UndercutOptions& options = {});

// A PNG of two oblique views side by side (left from above, right from below, where the
// overhangs' undersides show) with undercut faces red, zero-draft walls orange, the base
// blue and the rest grey. Throws tf::sim::Error when the file cannot be written.
void write_undercut_png(const Mesh& model, const UndercutReport& report, const std::string& path,
                        int width_px = 800, int height_px = 600);

// The check every mold passes before it is returned: throws tf::sim::Error("<what>: the
// <which> mold failed its check (...): not written; ...") unless `mold` is a closed,
// outward-oriented, non-self-intersecting solid whose volume is within `rel_tol` of
// `expected_m3`.
void check_mold(const Mesh& mold, double expected_m3, const std::string& which, const std::string& what,
                double rel_tol = 1e-3);

// Enclosed volume (m³) by the divergence theorem; positive for outward-oriented closed meshes.
double enclosed_volume(const Mesh& mesh);

}  // namespace tf::sim
